"""`fiiray submit SCENE ...`: upload a scene to a farm, submit a job, optionally wait for it.

A scene file is bundled with exactly the mesh files it references (what the loader reads); a
.zip or .tar.gz is uploaded as it is. Ctrl-C while waiting stops the waiting, not the job
(unless --cancel-on-interrupt).
"""

from __future__ import annotations

import argparse
import io
import sys
import time
import zipfile
from pathlib import Path
from typing import Any

from fiiray.cli_errors import EXIT_FAILURE, EXIT_INTERRUPTED, CliError
from fiiray.colour import DEFAULT_LOOK, DEFAULT_VIEW, LOOKS, VIEWS
from fiiray.farm_client import FarmClient, add_connection_arguments, connection
from fiiray.settings import FILTERS, INTEGRATORS, PSSMLT_INTEGRATORS

POLL_SECONDS = 0.5
# The farm denoises a job's final image after the job ends: this long may it take.
DENOISE_WAIT_SECONDS = 120.0
FINAL_STATES = ("finished", "failed", "cancelled")


def add_parser(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser("submit", help="submit a scene to a render farm")
    s.add_argument("scene", type=Path, help="scene file, scene folder, or a .zip / .tar.gz bundle")
    stop = s.add_mutually_exclusive_group()
    stop.add_argument("--spp", type=int, help="samples per pixel")
    stop.add_argument("--time", type=float, metavar="SECONDS", help="time budget")
    stop.add_argument("--target-error", type=float, metavar="E", help="relative error to reach")
    s.add_argument("--name", help="the job's name (default: the scene's file and the size)")
    s.add_argument(
        "--denoised-change",
        type=float,
        metavar="C",
        help="with --denoise: stop once the denoised image changes by less than C (relMSE) "
        "when every pixel's samples double",
    )
    s.add_argument("--seed", type=int)
    s.add_argument("--integrator", choices=INTEGRATORS)
    s.add_argument(
        "--max-depth", type=int, metavar="N", help="path segments; -1 unbounded (default: scene's)"
    )
    s.add_argument("--filter", choices=FILTERS, help="pixel filter (default: the scene's)")
    s.add_argument("--resolution", metavar="WxH")
    s.add_argument(
        "--pssmlt-integrator",
        choices=PSSMLT_INTEGRATORS,
        help="with --integrator pssmlt: what Metropolis drives (default path)",
    )
    s.add_argument(
        "--mode", choices=("tiles", "progressive"), help="default tiles (pssmlt: progressive)"
    )
    s.add_argument(
        "--aov", metavar="NAMES", help="comma-separated AOVs, served as layers of the EXR"
    )
    s.add_argument(
        "--denoise",
        action="store_true",
        help="denoise on the farm; -o then gets the denoised image (an .exr keeps the raw one "
        "as its Raw layer, a .png gets NAME.raw.png beside it)",
    )
    s.add_argument("--priority", type=int, default=0)
    add_connection_arguments(s)
    s.add_argument(
        "--wait",
        action="store_true",
        help="wait for the job, with a progress bar; Ctrl-C stops waiting, the job goes on",
    )
    s.add_argument(
        "--cancel-on-interrupt",
        action="store_true",
        help="with --wait or -o: Ctrl-C cancels the job on the farm too",
    )
    s.add_argument(
        "-o", "--output", type=Path, help="wait, then write the final image (.exr or .png)"
    )
    s.add_argument(
        "--view", choices=list(VIEWS), default=DEFAULT_VIEW, help="display view of a .png -o"
    )
    s.add_argument("--look", choices=list(LOOKS), default=DEFAULT_LOOK, help="look of a .png -o")
    s.set_defaults(func=cmd_submit)


def zip_folder(folder: Path) -> bytes:
    """Every file under `folder`, zipped with paths relative to it."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as z:
        for path in sorted(folder.rglob("*")):
            if path.is_file():
                z.write(path, path.relative_to(folder).as_posix())
    return buffer.getvalue()


def bundle_scene(scene: Path) -> tuple[str, bytes]:
    """(upload filename, bytes): archives as they are, a folder zipped whole, a scene file
    zipped with exactly the mesh files it references."""
    if scene.is_dir():
        return scene.name + ".zip", zip_folder(scene)
    if scene.suffix.lower() in (".zip", ".gz", ".tgz", ".tar"):
        return scene.name, scene.read_bytes()
    from fiiray.scene_loader import parse_scene

    description = parse_scene(scene)
    root = scene.parent.resolve()
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(scene, scene.name)
        for f in description.files:
            path = Path(f).resolve()
            z.write(path, path.relative_to(root).as_posix())
    return scene.stem + ".zip", buffer.getvalue()


def describe_job(job: dict[str, Any]) -> str:
    """What a submitted job renders and costs, as the farm answered (its settings and cost)."""
    s, cost = job["settings"], job["cost"]
    text = (
        f"  {s['width']}x{s['height']}, {s['integrator']}, up to {cost['spp_cap']:,} spp = "
        f"{cost['pixel_samples']:,} pixel samples; {cost['memory_bytes'] / 2**20:.1f} MiB "
        "held in the service"
    )
    if job["from_scene"]:
        text += f"; from the scene file: {', '.join(job['from_scene'])}"
    return text


def job_body(args: argparse.Namespace) -> dict[str, Any]:
    """The POST /jobs body the options ask for (the scene id apart)."""
    body: dict[str, Any] = {"priority": args.priority, "stop": {}}
    if args.mode:
        body["mode"] = args.mode
    if args.pssmlt_integrator:
        body["pssmlt"] = {"integrator": args.pssmlt_integrator}
    if args.spp:
        body["stop"]["spp"] = args.spp
    if args.time:
        body["stop"]["time_limit"] = args.time
    if args.target_error:
        body["stop"]["target_error"] = args.target_error
    if args.denoised_change is not None:
        body["stop"]["denoised_change"] = args.denoised_change
    for option in ("name", "seed", "integrator", "max_depth", "filter"):
        if getattr(args, option) is not None:
            body[option] = getattr(args, option)
    if args.aov:
        body["aovs"] = [name.strip() for name in args.aov.split(",") if name.strip()]
    if args.denoise:
        body["denoise"] = True
    if args.resolution:
        try:
            body["width"], body["height"] = (int(v) for v in args.resolution.lower().split("x"))
        except ValueError:
            raise CliError(
                f"--resolution must look like 640x480, not '{args.resolution}'"
            ) from None
    return body


def cmd_submit(args: argparse.Namespace) -> int:
    if args.output and args.output.suffix.lower() not in (".png", ".exr"):
        raise CliError(f"-o {args.output}: use .png or .exr")
    if not args.scene.exists():
        raise CliError(f"scene '{args.scene}' does not exist")
    body = job_body(args)
    with FarmClient(connection(args)) as client:
        try:
            filename, data = bundle_scene(args.scene)
        except (ValueError, OSError) as e:
            raise CliError(f"cannot bundle '{args.scene}': {e}") from None
        scene = client.json("POST", "/scenes", "upload", files={"file": (filename, data)})
        job = client.json("POST", "/jobs", "job", json={**body, "scene_id": scene["id"]})
        print(f"job {job['id']} submitted: {client.server}/api/v1/jobs/{job['id']}")
        print(describe_job(job))
        if not (args.wait or args.output):
            return 0
        try:
            job = _follow(client, job)
        except KeyboardInterrupt:
            return _interrupted(client, job["id"], args.cancel_on_interrupt)
        if job["state"] != "finished":
            raise CliError(
                f"job {job['id']} {job['state']}: {job.get('error') or ''}", EXIT_FAILURE
            )
        if args.output:
            ext = args.output.suffix.lower()
            image = f"/jobs/{job['id']}/image{ext}"
            display = {"view": args.view, "look": args.look} if ext == ".png" else {}
            if not args.denoise:
                client.save(image, "image", args.output, **display)
                return 0
            _wait_for_final_denoise(client, job)
            client.save(image, "denoised image", args.output, denoised="true", **display)
            if ext == ".png":
                from fiiray.render_output import raw_path

                client.save(image, "image", raw_path(args.output), **display)
    return 0


def _follow(client: FarmClient, job: dict[str, Any]) -> dict[str, Any]:
    """Poll the job until it ends, with a progress bar; its last status."""
    from tqdm import tqdm

    with tqdm(total=100, unit="%", bar_format="{l_bar}{bar}| {elapsed}<{remaining}") as bar:
        while job["state"] not in FINAL_STATES:
            time.sleep(POLL_SECONDS)
            job = client.json("GET", f"/jobs/{job['id']}", "job status")
            bar.n = round(100 * job["progress"], 1)
            bar.set_postfix_str(f"{job['samples_done']:.1f} spp")
            bar.refresh()
    return job


def _interrupted(client: FarmClient, job_id: str, cancel: bool) -> int:
    """Ctrl-C while waiting: the job goes on on the farm, unless asked to cancel it."""
    if cancel:
        client.json("POST", f"/jobs/{job_id}/cancel", "cancel")
        print(f"\nfiiray: job {job_id} cancelled", file=sys.stderr)
    else:
        print(
            f"\nfiiray: stopped waiting; job {job_id} goes on on the farm "
            f"(fiiray jobs show {job_id}; fiiray jobs cancel {job_id}; "
            f"fiiray jobs download {job_id} -o FILE)",
            file=sys.stderr,
        )
    return EXIT_INTERRUPTED


def _wait_for_final_denoise(client: FarmClient, job: dict[str, Any]) -> None:
    """Wait until the farm denoised the job's final image (it does so after the job ends)."""
    deadline = time.monotonic() + DENOISE_WAIT_SECONDS
    while job["denoised_version"] != job["image_version"]:
        if job["denoise_error"]:
            raise CliError(f"job {job['id']}: {job['denoise_error']}", EXIT_FAILURE)
        if time.monotonic() > deadline:
            message = f"job {job['id']}: no denoised image after {DENOISE_WAIT_SECONDS:g} s"
            raise CliError(message, EXIT_FAILURE)
        time.sleep(POLL_SECONDS)
        job = client.json("GET", f"/jobs/{job['id']}", "job status")
