"""Request bodies are judged before they are read: a real `fiiray serve` (uvicorn) and raw
sockets, so that what the service does while a body is still arriving can be seen."""

from __future__ import annotations

import json
import select
import socket
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path

import httpx
import pytest
from farm_harness import TOKEN, FarmHarness, served_farm

from fiiray.service.keys import KeyStore, Role
from fiiray.service.openapi import openapi_document
from fiiray.service.settings import MIB

UPLOAD_LIMIT = 4 * MIB
HOSTILE_BYTES = 200 * MIB
BLOCK = bytes(256 * 1024)
MULTIPART_HEAD = (
    b"--b0undary\r\n"
    b'Content-Disposition: form-data; name="file"; filename="big.zip"\r\n'
    b"Content-Type: application/octet-stream\r\n\r\n"
)


@pytest.fixture
def farm(tmp_path: Path, redis_url: str) -> Iterator[FarmHarness]:
    with served_farm(tmp_path, redis_url, FIIRAY_MAX_UPLOAD_BYTES=str(UPLOAD_LIMIT)) as harness:
        yield harness


def _rss_bytes(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    raise AssertionError(f"no VmRSS for process {pid}")


class PeakRss:
    """The highest resident set size of a process while the `with` block runs."""

    def __init__(self, pid: int) -> None:
        self.pid = pid
        self.before = _rss_bytes(pid)
        self.peak = self.before
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)

    def _sample(self) -> None:
        while not self._done.wait(0.01):
            self.peak = max(self.peak, _rss_bytes(self.pid))

    def __enter__(self) -> PeakRss:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._done.set()
        self._thread.join()
        self.peak = max(self.peak, _rss_bytes(self.pid))

    @property
    def growth(self) -> int:
        return self.peak - self.before


def _blocks(total: int, first: bytes = b"") -> Iterator[bytes]:
    yield first
    sent = len(first)
    while sent < total:
        block = BLOCK[: total - sent]
        sent += len(block)
        yield block


def _chunked(blocks: Iterable[bytes]) -> Iterator[bytes]:
    # HTTP/1.1 chunked transfer encoding, without the final empty chunk: the body never ends.
    for block in blocks:
        if block:
            yield b"%x\r\n%s\r\n" % (len(block), block)


def _head(port: int, method: str, path: str, headers: dict[str, str]) -> bytes:
    lines = [
        f"{method} {path} HTTP/1.1",
        f"Host: 127.0.0.1:{port}",
        *(f"{k}: {v}" for k, v in headers.items()),
    ]
    return ("\r\n".join(lines) + "\r\n\r\n").encode()


def _send_until_answered(
    port: int, head: bytes, pieces: Iterable[bytes], timeout: float = 10.0
) -> tuple[int, dict[str, object], int]:
    """Send a request piece by piece, stopping as soon as an answer arrives. Returns the
    status, the JSON body and how many body bytes were sent."""
    with socket.create_connection(("127.0.0.1", port)) as sock:
        sock.sendall(head)
        sent = 0
        for piece in pieces:
            if select.select([sock], [], [], 0)[0]:
                break
            sock.sendall(piece)
            sent += len(piece)
        sock.settimeout(timeout)
        response = b""
        while b"\r\n\r\n" not in response:
            data = sock.recv(65536)
            assert data, f"the connection closed without an answer: {response!r}"
            response += data
        head_part, _, body = response.partition(b"\r\n\r\n")
        lines = head_part.decode().split("\r\n")
        status = int(lines[0].split()[1])
        length = next(
            int(v)
            for k, _, v in (h.partition(":") for h in lines[1:])
            if k.lower() == "content-length"
        )
        while len(body) < length:
            body += sock.recv(65536)
        return status, json.loads(body), sent


def test_bodies_without_the_token_are_refused_before_they_are_read(farm: FarmHarness) -> None:
    assert farm.service is not None
    anonymous = httpx.Client(base_url=farm.url, timeout=120)
    requests = [
        ("/api/v1/jobs", {"Content-Type": "application/json"}, True),
        ("/api/v1/jobs", {"Content-Type": "application/octet-stream"}, False),
        ("/api/v1/scenes", {"Content-Type": "multipart/form-data; boundary=b0undary"}, False),
    ]
    with anonymous:
        for path, headers, with_length in requests:
            if with_length:
                headers = {**headers, "Content-Length": str(HOSTILE_BYTES)}
            with PeakRss(farm.service.pid) as rss:
                r = anonymous.post(path, content=_blocks(HOSTILE_BYTES), headers=headers)
            assert r.status_code == 401, (path, r.text)
            assert "missing API key" in r.json()["detail"]
            assert rss.growth <= 50 * MIB, (path, headers, f"RSS grew {rss.growth / MIB:.0f} MB")
        # Refused from the headers: the answer comes before any of the body was sent.
        head = _head(farm.port, "POST", "/api/v1/jobs", {"Content-Length": str(HOSTILE_BYTES)})
        status, body, _ = _send_until_answered(farm.port, head, [])
        assert status == 401, body
        wrong = {"Authorization": "Bearer not-the-token", "Transfer-Encoding": "chunked"}
        head = _head(farm.port, "POST", "/api/v1/scenes", wrong)
        assert _send_until_answered(farm.port, head, [])[0] == 401
        # A valid key whose role may not send bodies: 403 from the headers too.
        read_key = KeyStore(farm.data / "api-keys.json").create("reader", Role.READ)
        reader = {"Authorization": f"Bearer {read_key}", "Content-Length": str(HOSTILE_BYTES)}
        status, body, _ = _send_until_answered(
            farm.port, _head(farm.port, "POST", "/api/v1/jobs", reader), []
        )
        assert status == 403 and "role read" in str(body["detail"]), body


def test_oversize_bodies_with_the_token_get_413_before_they_are_sent(farm: FarmHarness) -> None:
    auth = {"Authorization": f"Bearer {TOKEN}"}
    multipart = {**auth, "Content-Type": "multipart/form-data; boundary=b0undary"}
    # Refused by Content-Length at once: nothing of the body is sent.
    head = _head(
        farm.port, "POST", "/api/v1/scenes", {**multipart, "Content-Length": str(HOSTILE_BYTES)}
    )
    status, body, _ = _send_until_answered(farm.port, head, [])
    assert status == 413 and "FIIRAY_MAX_UPLOAD_BYTES" in str(body["detail"]), body
    # A chunked upload declares no length: it is counted and refused once past the limit,
    # long before its end.
    head = _head(farm.port, "POST", "/api/v1/scenes", {**multipart, "Transfer-Encoding": "chunked"})
    pieces = _chunked(_blocks(HOSTILE_BYTES, MULTIPART_HEAD))
    status, body, sent = _send_until_answered(farm.port, head, pieces)
    assert status == 413 and "FIIRAY_MAX_UPLOAD_BYTES" in str(body["detail"]), body
    assert sent < UPLOAD_LIMIT + 32 * MIB, f"answered only after {sent / MIB:.0f} MB"
    # The service is still well and the job endpoint's own, smaller limit holds too.
    head = _head(farm.port, "POST", "/api/v1/jobs", {**auth, "Content-Length": str(2 * MIB)})
    status, body, _ = _send_until_answered(farm.port, head, [])
    assert status == 413 and "FIIRAY_MAX_REQUEST_BYTES" in str(body["detail"]), body
    assert farm.client.get("/api/v1/jobs").status_code == 200


def test_every_endpoint_judges_a_body_by_its_headers(farm: FarmHarness) -> None:
    """On every route, a body without the token gets 401 and one above the limit 413, from
    the gate: endpoints that take no body (cancel, say) never see such a request."""
    endpoints = [
        (method.upper(), path.replace("{job_id}", "x").replace("{scene_id}", "x"))
        for path, operations in openapi_document()["paths"].items()
        for method in operations
    ]
    assert len(endpoints) >= 12
    too_big = str(2 * UPLOAD_LIMIT)
    for method, path in [*endpoints, ("GET", "/"), ("POST", "/nowhere")]:
        head = _head(farm.port, method, path, {"Content-Length": too_big})
        assert _send_until_answered(farm.port, head, [])[0] == 401, (method, path)
        auth = {"Content-Length": too_big, "Authorization": f"Bearer {TOKEN}"}
        head = _head(farm.port, method, path, auth)
        assert _send_until_answered(farm.port, head, [])[0] == 413, (method, path)
