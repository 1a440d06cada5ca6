"""`fiiray jobs list|show|cancel|pause|resume|delete|download`: a farm's jobs, through its API.

The server and key are found as for `fiiray submit` (fiiray/farm_client.py).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from fiiray.cli_errors import CliError
from fiiray.farm_client import FarmClient, add_connection_arguments, connection

# The job actions that are a POST to /jobs/{id}/ACTION, and what the command says after each.
ACTIONS = {"cancel": "cancelled", "pause": "paused", "resume": "resumed"}
NAME_WIDTH = 32


def add_parser(sub: argparse._SubParsersAction) -> None:
    j = sub.add_parser("jobs", help="list, show, steer and download a farm's jobs")
    actions = j.add_subparsers(dest="action", required=True, metavar="ACTION")
    listing = actions.add_parser("list", help="every job, newest first")
    listing.add_argument("--json", action="store_true", help="the API's answer, as JSON")
    show = actions.add_parser("show", help="one job's state, progress and settings")
    show.add_argument("job", help="job id")
    show.add_argument("--json", action="store_true", help="the API's answer, as JSON")
    parsers = [listing, show]
    for action, done in ACTIONS.items():
        p = actions.add_parser(action, help=f"the job is {done} (its owner or an admin)")
        p.add_argument("job", help="job id")
        parsers.append(p)
    delete = actions.add_parser("delete", help="cancel the job if active, remove it and its images")
    delete.add_argument("job", help="job id")
    download = actions.add_parser("download", help="the job's image so far (or its final one)")
    download.add_argument("job", help="job id")
    download.add_argument(
        "-o", "--output", type=Path, required=True, help="image file: .exr (linear) or .png"
    )
    download.add_argument(
        "--denoised", action="store_true", help="the denoised image (jobs submitted --denoise)"
    )
    download.add_argument(
        "--exposure", type=float, default=0.0, help=".png: exposure in stops (default 0)"
    )
    parsers += [delete, download]
    for p in parsers:
        add_connection_arguments(p)
    j.set_defaults(func=cmd_jobs)


def _duration(seconds: float | None) -> str:
    if seconds is None:
        return "-"
    minutes, s = divmod(round(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02}:{s:02}" if hours else f"{minutes}:{s:02}"


def format_jobs(jobs: list[dict[str, Any]]) -> str:
    """One line a job: id, state, progress, samples, size, owner, name."""
    header = f"{'ID':<16}  {'STATE':<9}  {'DONE':>5}  {'SPP':>8}  {'SIZE':>11}  {'OWNER':<12}  NAME"
    lines = [header]
    for job in jobs:
        s = job["settings"]
        name = job["name"]
        if len(name) > NAME_WIDTH:
            name = name[: NAME_WIDTH - 1] + "…"
        lines.append(
            f"{job['id']:<16}  {job['state']:<9}  {100 * job['progress']:>4.0f}%  "
            f"{job['samples_done']:>8.1f}  {str(s['width']) + 'x' + str(s['height']):>11}  "
            f"{job['owner']:<12}  {name}"
        )
    return "\n".join(lines)


def format_job(job: dict[str, Any]) -> str:
    """A job's status as `label: value` lines."""
    s, chunks, stop = job["settings"], job["chunks"], job["stop"]
    rules = [
        f"{v} {unit}".strip()
        for v, unit in (
            (stop["spp"], "spp"),
            (stop["time_limit"] and _duration(stop["time_limit"]), ""),
            (stop["target_error"], "relative error"),
        )
        if v
    ]
    ended = job["stop_reason"]
    rows = [
        ("job", f"{job['id']}  {job['name']}"),
        ("owner", job["owner"]),
        ("state", job["state"] + (f" ({ended})" if ended and ended != job["state"] else "")),
        ("created", time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(job["created_at"]))),
        (
            "render",
            f"{s['width']}x{s['height']}, {s['integrator']}, max depth {s['max_depth']}, "
            f"{s['filter']} filter, seed {s['seed']}; {job['mode']}",
        ),
        ("stop at", ", ".join(rules) or "-"),
        (
            "progress",
            f"{100 * job['progress']:.1f}%, {job['samples_done']:.1f} spp, "
            f"{_duration(job['elapsed'])} elapsed, {_duration(job['eta'])} to go",
        ),
        ("error est.", f"{job['error_estimate']:.4g}" if job["error_estimate"] else "-"),
        (
            "chunks",
            f"{chunks['issued']} issued, {chunks['done']} done, {chunks['failed']} failed, "
            f"{chunks['in_flight']} in flight",
        ),
    ]
    if job["denoise"]:
        version = job["denoised_version"]
        text = f"image version {version}" if version is not None else "none yet"
        if job["denoise_error"]:
            text += f"; {job['denoise_error']}"
        rows.append(("denoised", text))
    if job["error"]:
        rows.append(("error", job["error"]))
    rows += [("chunk error", f"{e['chunk_id']}: {e['error']}") for e in job["chunk_errors"][-3:]]
    return "\n".join(f"{label + ':':<12} {text}" for label, text in rows)


def cmd_jobs(args: argparse.Namespace) -> int:
    with FarmClient(connection(args), need_token=args.action not in ("list", "show")) as client:
        if args.action == "list":
            jobs = client.json("GET", "/jobs", "listing jobs")
            print(json.dumps(jobs, indent=2) if args.json else format_jobs(jobs))
        elif args.action == "show":
            job = client.json("GET", f"/jobs/{args.job}", "job")
            print(json.dumps(job, indent=2) if args.json else format_job(job))
        elif args.action in ACTIONS:
            job = client.json("POST", f"/jobs/{args.job}/{args.action}", args.action)
            print(f"job {args.job} {ACTIONS[args.action]}: now {job['state']}")
        elif args.action == "delete":
            client.request("DELETE", f"/jobs/{args.job}", "delete")
            print(f"job {args.job} deleted")
        else:
            ext = args.output.suffix.lower()
            if ext not in (".png", ".exr"):
                raise CliError(f"-o {args.output}: use .png or .exr")
            params: dict[str, Any] = {"denoised": "true"} if args.denoised else {}
            if ext == ".png" and args.exposure:
                params["exposure"] = args.exposure
            client.save(f"/jobs/{args.job}/image{ext}", "image", args.output, **params)
    return 0
