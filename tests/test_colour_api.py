"""The farm's colour endpoints and image.png's view and look, in process against a real Redis."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from app_harness import AUTH, client_for, upload

from fiiray import colour
from fiiray.imageio import read_image, tone_map
from fiiray.render import ChunkBuffers
from fiiray.view_lut import bake


def test_image_png_takes_a_view_and_a_look_and_names_the_known_ones(
    tmp_path: Path, redis_url: str
) -> None:
    with client_for(tmp_path, redis_url) as client:
        body = {"scene_id": upload(client), "width": 6, "height": 2}
        job_id = client.post("/api/v1/jobs", json=body, headers=AUTH).json()["id"]
        # Merged samples without a worker: a ramp over ten stops, so the views differ.
        ramp = (0.01 * 2.0 ** np.linspace(0, 10, 36)).reshape(2, 6, 3)
        farm = client.app.state.farm
        farm.frames[job_id].add(
            "x", ChunkBuffers(ramp, np.ones((2, 6)), ramp**2, (0, 0, 6, 2), (0, 1)), 0
        )
        linear = np.frombuffer(client.get(f"/api/v1/jobs/{job_id}/image.f32").content, "<f4")
        linear = linear.reshape(2, 6, 3)
        url = f"/api/v1/jobs/{job_id}/image.png"
        shown = {}
        for view, look in (("standard", "none"), ("aces", "none"), ("filmic", "high-contrast")):
            r = client.get(url, params={"view": view, "look": look, "exposure": -1})
            assert r.status_code == 200, r.text
            (tmp_path / "a.png").write_bytes(r.content)
            shown[view] = np.round(read_image(tmp_path / "a.png") * 255).astype(np.uint8)
            expected = tone_map(linear, exposure=-1, view=view, look=look)
            np.testing.assert_array_equal(shown[view], expected)
        assert len({v.tobytes() for v in shown.values()}) == 3
        r = client.get(url, params={"view": "agx"})
        assert r.status_code == 422
        [error] = r.json()["detail"]
        assert error["loc"] == ["query", "view"]
        assert all(f"'{v}'" in error["msg"] for v in colour.VIEWS), error
        r = client.get(url, params={"look": "punchy"})
        assert r.status_code == 422 and "gamut-compress" in r.text
        r = client.get(url, params={"view": "filmic", "gamma": 2.2})
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["query", "gamma"]


def test_the_views_and_their_luts_are_served(tmp_path: Path, redis_url: str) -> None:
    with client_for(tmp_path, redis_url) as client:
        listed = client.get("/api/v1/colour/views").json()
        assert [v["name"] for v in listed["views"]] == ["standard", "filmic", "aces"]
        assert [v["name"] for v in listed["looks"]][0] == "none"
        assert (listed["default_view"], listed["default_look"]) == ("standard", "none")
        assert listed["working_space"] == "Linear Rec.709 (sRGB)"
        r = client.get("/api/v1/colour/views/filmic/lut", params={"look": "low-contrast"})
        assert r.status_code == 200 and r.headers["content-type"] == "application/octet-stream"
        n = int(r.headers["x-lut-size"])
        table = np.frombuffer(r.content, "<f4").reshape(n, n, n, 3)
        np.testing.assert_array_equal(table, bake("filmic", "low-contrast").table)
        assert float(r.headers["x-lut-log2-min"]) < 0 < float(r.headers["x-lut-log2-max"])
        r = client.get("/api/v1/colour/views/agx/lut")
        assert r.status_code == 422 and "'filmic'" in r.text
