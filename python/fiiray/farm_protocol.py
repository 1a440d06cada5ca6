"""The contract between the farm service and its workers: Redis keys, stream messages, buffers.

The service is the only writer of job and chunk state. It queues chunks on the CHUNK_STREAM
(consumer group CHUNK_GROUP, one consumer per worker) and reads what workers say about them on
the REPORT_STREAM (consumer group REPORT_GROUP). A chunk's stream entry stays pending until the
service has durably merged or re-queued it, so a worker that dies leaves its chunk pending, where
the service's timeout checker finds it. Workers write only their own heartbeat hash and reports.
"""

from __future__ import annotations

import dataclasses
import json
import struct
from dataclasses import dataclass
from typing import Any

import numpy as np

from fiiray.render import ChunkBuffers

CHUNK_STREAM = "fiiray:chunks"
CHUNK_GROUP = "workers"
REPORT_STREAM = "fiiray:reports"
REPORT_GROUP = "service"
WORKERS_SET = "fiiray:workers"

# Job states in which a worker keeps rendering the job's chunks; in any other state (cancelled,
# failed, deleted: the key is gone) it aborts. Paused jobs finish the chunks already handed out.
JOB_STATES_TO_RENDER = frozenset({"queued", "running", "paused"})

# Report types a worker sends about a chunk.
REPORT_DONE = "done"  # buffers attached
REPORT_FAILED = "failed"  # error text attached; the chunk is retried on another worker
REPORT_DECLINED = "declined"  # the worker is excluded from this chunk; re-queue it elsewhere
REPORT_ABORTED = "aborted"  # the job is no longer to be rendered (cancelled, failed, deleted)
REPORT_HANDED_BACK = "handed_back"  # the worker is shutting down; re-queue without blame
REPORT_TYPES = frozenset(
    {REPORT_DONE, REPORT_FAILED, REPORT_DECLINED, REPORT_ABORTED, REPORT_HANDED_BACK}
)


def job_key(job_id: str) -> str:
    """Hash of a job's state; workers read its `state` field to know whether to go on."""
    return f"fiiray:job:{job_id}"


def worker_key(worker_id: str) -> str:
    """Hash a worker keeps fresh: host, cores, last_seen, current chunk, samples per second."""
    return f"fiiray:worker:{worker_id}"


@dataclass(frozen=True)
class ChunkTask:
    """One chunk handed to a worker: render samples [first, first + count) of `rect`."""

    chunk_id: str
    job_id: str
    attempt: int
    scene_id: str
    settings: dict[str, Any]  # RenderSettings fields
    rect: tuple[int, int, int, int]
    samples: tuple[int, int]
    exclude: tuple[str, ...] = ()  # workers that must not render it (failed it, blocklisted)

    def to_fields(self) -> dict[str, str]:
        return {
            "chunk": self.chunk_id,
            "job": self.job_id,
            "attempt": str(self.attempt),
            "scene": self.scene_id,
            "settings": json.dumps(self.settings, separators=(",", ":")),
            "rect": ",".join(map(str, self.rect)),
            "samples": ",".join(map(str, self.samples)),
            "exclude": ",".join(self.exclude),
        }

    @classmethod
    def from_fields(cls, fields: dict[Any, Any]) -> ChunkTask:
        f = {_text(k): _text(v) for k, v in fields.items()}
        x0, y0, x1, y1 = (int(v) for v in f["rect"].split(","))
        first, count = (int(v) for v in f["samples"].split(","))
        return cls(
            chunk_id=f["chunk"],
            job_id=f["job"],
            attempt=int(f["attempt"]),
            scene_id=f["scene"],
            settings=json.loads(f["settings"]),
            rect=(x0, y0, x1, y1),
            samples=(first, count),
            exclude=tuple(w for w in f.get("exclude", "").split(",") if w),
        )


@dataclass(frozen=True)
class ChunkReport:
    """What a worker says about a chunk entry it read from the chunk stream."""

    type: str
    chunk_id: str
    job_id: str
    attempt: int
    entry_id: str  # the chunk stream entry it answers
    worker_id: str
    error: str = ""
    seconds: float = 0.0
    buffers: bytes = b""  # encode_buffers(...) for REPORT_DONE

    def to_fields(self) -> dict[str, str | bytes]:
        fields: dict[str, str | bytes] = {
            f.name: str(getattr(self, f.name)) for f in dataclasses.fields(self)
        }
        fields["buffers"] = self.buffers
        return fields

    @classmethod
    def from_fields(cls, fields: dict[Any, Any]) -> ChunkReport:
        f = {_text(k): v for k, v in fields.items()}
        kind = _text(f["type"])
        if kind not in REPORT_TYPES:
            raise ValueError(f"unknown report type {kind!r}")
        return cls(
            type=kind,
            chunk_id=_text(f["chunk_id"]),
            job_id=_text(f["job_id"]),
            attempt=int(_text(f["attempt"])),
            entry_id=_text(f["entry_id"]),
            worker_id=_text(f["worker_id"]),
            error=_text(f.get("error", b"")),
            seconds=float(_text(f.get("seconds", b"0"))),
            buffers=bytes(f.get("buffers", b"")),
        )


def _text(value: Any) -> str:
    return value.decode() if isinstance(value, bytes | bytearray) else str(value)


_HEADER_SIZE = struct.Struct("<I")


def encode_buffers(buffers: ChunkBuffers) -> bytes:
    """The chunk's float64 sums as bytes: a length-prefixed JSON header, then the raw arrays
    (radiance, weight, radiance², the splats if any, then the AOVs in the header's order)."""
    arrays = [buffers.radiance, buffers.weight, buffers.radiance_sq]
    if buffers.splat is not None:
        arrays.append(buffers.splat)
    arrays += list(buffers.aovs.values())
    header = json.dumps(
        {
            "rect": list(buffers.rect),
            "samples": list(buffers.samples),
            "nonfinite": buffers.nonfinite_samples,
            "brightness": buffers.brightness,
            "aovs": list(buffers.aovs),
            "shapes": [list(a.shape) for a in arrays],
        }
    ).encode()
    body = b"".join(np.ascontiguousarray(a, dtype="<f8").tobytes() for a in arrays)
    return _HEADER_SIZE.pack(len(header)) + header + body


def decode_buffers(data: bytes) -> ChunkBuffers:
    """Inverse of encode_buffers; a malformed payload is a ValueError."""
    try:
        (size,) = _HEADER_SIZE.unpack_from(data)
        header = json.loads(data[_HEADER_SIZE.size : _HEADER_SIZE.size + size])
        offset = _HEADER_SIZE.size + size
        arrays = []
        for shape in header["shapes"]:
            n = int(np.prod(shape))
            arrays.append(np.frombuffer(data, "<f8", n, offset).reshape(shape).copy())
            offset += 8 * n
        names = [str(n) for n in header.get("aovs", [])]
        if len(set(names)) != len(names):
            raise ValueError("AOV names repeat")
        sums = len(arrays) - len(names)
        if offset != len(data) or sums not in (3, 4):
            raise ValueError("payload size does not match its header")
        x0, y0, x1, y1 = header["rect"]
        h, w = y1 - y0, x1 - x0
        if arrays[0].shape != (h, w, 3) or arrays[1].shape != (h, w):
            raise ValueError("buffer shapes do not match the rectangle")
        aovs = dict(zip(names, arrays[sums:], strict=True))
        if any(a.shape[:2] != (h, w) for a in aovs.values()):
            raise ValueError("AOV shapes do not match the rectangle")
        raw = header.get("brightness")
        brightness = None if raw is None else (float(raw[0]), int(raw[1]))
    except (struct.error, KeyError, TypeError, IndexError, json.JSONDecodeError) as e:
        raise ValueError(f"malformed chunk buffers: {e}") from None
    return ChunkBuffers(
        radiance=arrays[0],
        weight=arrays[1],
        radiance_sq=arrays[2],
        rect=(x0, y0, x1, y1),
        samples=(int(header["samples"][0]), int(header["samples"][1])),
        nonfinite_samples=int(header["nonfinite"]),
        splat=arrays[3] if sums == 4 else None,
        brightness=brightness,
        aovs=aovs,
    )
