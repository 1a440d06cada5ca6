"""Workers on other hosts: the service on one address of a private link, each worker in a network
namespace of its own (a host of its own as far as the network goes), reaching the API and the
embedded Redis (with its password) over that link only. Nothing leaves the machine: the link is
a bridge the test makes and removes. Needs root for `ip netns` (the test machines run as root)."""

from __future__ import annotations

import os
import subprocess
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from farm_harness import SCENES, TOKEN, FarmHarness, reference_image
from test_farm_e2e import assert_same_image

CORNELL = SCENES / "cornell-box"
CORNELL_FILE = CORNELL / "cornell-box.xml"
# A block reserved for benchmarking networks (RFC 2544): never a real network's.
SERVICE_ADDRESS = "198.18.213.1"


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True)


class Hosts:
    """A bridge holding the service's address, and namespaces `names` hanging off it."""

    def __init__(self, names: list[str]) -> None:
        tag = f"{os.getpid() % 10000}"
        self.bridge = f"fb{tag}"
        self.namespaces = {name: f"fiiray-{name}-{tag}" for name in names}
        self.links = {name: f"f{name[0]}{tag}h" for name in names}
        try:
            self._make(names, tag)
        except BaseException:
            self.close()  # what was made so far
            raise

    def _make(self, names: list[str], tag: str) -> None:
        _ip("link", "add", self.bridge, "type", "bridge")
        _ip("addr", "add", f"{SERVICE_ADDRESS}/24", "dev", self.bridge)
        _ip("link", "set", self.bridge, "up")
        for k, name in enumerate(names):
            ns, host_end, guest_end = self.namespaces[name], self.links[name], f"f{name[0]}{tag}g"
            _ip("netns", "add", ns)
            _ip("link", "add", host_end, "type", "veth", "peer", "name", guest_end)
            _ip("link", "set", guest_end, "netns", ns)
            _ip("link", "set", host_end, "master", self.bridge)
            _ip("link", "set", host_end, "up")
            _ip("-n", ns, "addr", "add", f"198.18.213.{10 + k}/24", "dev", guest_end)
            _ip("-n", ns, "link", "set", guest_end, "up")
            _ip("-n", ns, "link", "set", "lo", "up")

    def cut(self, name: str) -> None:
        """Takes the host's link down: its packets go nowhere, as with a pulled cable."""
        _ip("link", "set", self.links[name], "down")

    def close(self) -> None:
        for name, ns in self.namespaces.items():
            subprocess.run(["ip", "link", "del", self.links[name]], capture_output=True)
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)
        subprocess.run(["ip", "link", "del", self.bridge], capture_output=True)


@pytest.fixture
def hosts() -> Iterator[Hosts]:
    made = Hosts(["alpha", "beta"])
    try:
        yield made
    finally:
        made.close()


@pytest.fixture
def remote_farm(tmp_path: Path, hosts: Hosts) -> Iterator[FarmHarness]:
    # The embedded Redis (the harness's own Redis listens on loopback only, which a namespace
    # cannot reach): `serve --host` on the link's address makes it listen there too.
    farm = FarmHarness(tmp_path, redis_url="")
    farm.url = f"http://{SERVICE_ADDRESS}:{farm.port}"
    farm.client = httpx.Client(
        base_url=farm.url, headers={"Authorization": f"Bearer {TOKEN}"}, timeout=60
    )
    try:
        farm.start_service(embedded_redis=True, host=SERVICE_ADDRESS)
        yield farm
    finally:
        farm.close()


def start_remote_worker(farm: FarmHarness, hosts: Hosts, name: str) -> subprocess.Popen[bytes]:
    """A worker in `name`'s namespace that knows only the API's address; it asks the API for
    the Redis URL (and its password) and downloads the scene's bundle from it."""
    launcher = ("ip", "netns", "exec", hosts.namespaces[name])
    return farm.start_worker(ask_api_for_redis=True, grace=2, launcher=launcher)


def _hosts_that_rendered(farm: FarmHarness) -> int:
    """Workers that have rendered a chunk (their last chunk's sample rate is known)."""
    return sum(w["samples_per_second"] > 0 for w in farm.client.get("/api/v1/workers").json())


def _job_on_both_hosts(farm: FarmHarness, hosts: Hosts, spp: int, chunk: int, seed: int) -> dict:
    """The Cornell box at 48 x 32 in 16-pixel tiles, a worker on each host."""
    scene_id = farm.upload(CORNELL)
    for name in hosts.namespaces:
        start_remote_worker(farm, hosts, name)
    return farm.submit(
        scene_id,
        width=48,
        height=32,
        tile_size=16,
        samples_per_chunk=chunk,
        seed=seed,
        stop={"spp": spp},
    )


def test_a_job_renders_across_two_hosts_equal_to_the_local_render(
    remote_farm: FarmHarness, hosts: Hosts
) -> None:
    job = _job_on_both_hosts(remote_farm, hosts, spp=256, chunk=32, seed=3)
    done = remote_farm.wait(job["id"], timeout=120)
    assert _hosts_that_rendered(remote_farm) == 2
    assert_same_image(remote_farm.image(job["id"]), reference_image(CORNELL_FILE, done))


def test_a_host_whose_link_goes_down_has_its_chunks_rendered_by_the_other(
    remote_farm: FarmHarness, hosts: Hosts
) -> None:
    spp = 4096
    job = _job_on_both_hosts(remote_farm, hosts, spp=spp, chunk=256, seed=4)
    remote_farm.wait_for(
        lambda: _hosts_that_rendered(remote_farm) == 2, timeout=60, what="both hosts rendering"
    )
    assert remote_farm.job(job["id"])["state"] == "running"
    hosts.cut("alpha")
    # alpha's heartbeats stop arriving: once it counts as lost, its chunks go to beta.
    done = remote_farm.wait(job["id"], timeout=180)
    assert done["samples_done"] == spp
    states = [w["state"] for w in remote_farm.client.get("/api/v1/workers").json()]
    assert len(states) == 2 and states.count("gone") == 1, states
    assert_same_image(remote_farm.image(job["id"]), reference_image(CORNELL_FILE, done))
