"""/api/v1/jobs: submit, follow, steer and fetch the images of render jobs."""

from __future__ import annotations

import asyncio
import dataclasses
import secrets
from collections.abc import AsyncIterator, Callable
from typing import Annotated, Any, TypeVar

from fastapi import APIRouter, Depends, HTTPException, Query, Request, Response, status
from fastapi.sse import EventSourceResponse, ServerSentEvent

from fiiray.denoise import DenoiseError, check_available, guided
from fiiray.imageio import encode_image
from fiiray.service.api_document import binary, errors
from fiiray.service.auth import Reader, Writer
from fiiray.service.farm import Farm
from fiiray.service.job import FINAL_STATES, JobSpec, JobStateError
from fiiray.service.models import ImageEvent, JobCreate, JobStatus
from fiiray.service.validation_errors import unprocessable
from fiiray.settings import SPLATTING_INTEGRATORS, RenderSettings

router = APIRouter(prefix="/api/v1/jobs", tags=["jobs"])
T = TypeVar("T")

DEFAULT_SAMPLES_PER_CHUNK = {"tiles": 16, "progressive": 4}
# Server-sent event streams repeat the status this often so proxies keep them open.
KEEPALIVE_SECONDS = 15.0


def _farm(request: Request) -> Farm:
    return request.app.state.farm


def _spec(request: Request, body: JobCreate) -> JobSpec:
    settings = request.app.state.settings
    info = request.app.state.scenes.get(body.scene_id)
    if info is None:
        raise unprocessable(
            ("scene_id",), f"scene_id {body.scene_id}: no such scene; upload it first"
        )
    scene_settings = info["info"].get("settings", {})
    stop = body.stop
    spp_default = None if (stop.time_limit or stop.target_error) else scene_settings.get("spp")
    overrides = {
        "width": body.width,
        "height": body.height,
        "integrator": body.integrator,
        "max_depth": body.max_depth,
        "seed": body.seed,
        "spp": stop.spp or spp_default,
        "aovs": body.aovs,
    }
    if body.pssmlt is not None:
        overrides.update(
            pssmlt_integrator=body.pssmlt.integrator,
            pssmlt_large_step=body.pssmlt.large_step,
            pssmlt_chains=body.pssmlt.chains,
        )
    for field, asked in (("aovs", bool(body.aovs)), ("denoise", body.denoise)):
        if asked and (body.integrator or scene_settings.get("integrator")) == "pssmlt":
            raise unprocessable(
                (field,),
                f"{field} needs AOVs, rendered from each pixel's camera samples, which pssmlt "
                "does not take: use the path, simple, light or bidir integrator",
            )
    if body.denoise:
        try:
            check_available()
        except DenoiseError as e:
            raise unprocessable(("denoise",), f"this farm cannot denoise: {e}") from None
    try:
        render = RenderSettings(**scene_settings).merge(overrides)
    except (TypeError, ValueError) as e:
        raise unprocessable((), f"settings: {e}") from None
    if body.denoise:
        render = guided(render)
    if render.width > settings.max_width or render.height > settings.max_height:
        field = "width" if render.width > settings.max_width else "height"
        raise unprocessable(
            (field,),
            f"resolution {render.width}x{render.height} is above this farm's limit "
            f"{settings.max_width}x{settings.max_height} (FIIRAY_MAX_WIDTH/FIIRAY_MAX_HEIGHT)",
        )
    spp_cap = stop.spp or spp_default or settings.max_spp
    if spp_cap > settings.max_spp:
        raise unprocessable(
            ("stop", "spp"),
            f"stop.spp {spp_cap} is above this farm's limit {settings.max_spp} (FIIRAY_MAX_SPP)",
        )
    splatting = render.integrator in SPLATTING_INTEGRATORS
    if stop.target_error is not None and splatting:
        raise unprocessable(
            ("stop", "target_error"),
            f"stop.target_error needs per-pixel variances, which the {render.integrator} "
            "integrator's splats do not carry: give stop.spp or stop.time_limit instead",
        )
    if body.pssmlt is not None and render.integrator != "pssmlt":
        raise unprocessable(
            ("pssmlt",), f"pssmlt options given for integrator {render.integrator!r}"
        )
    mode = body.mode or ("progressive" if render.integrator == "pssmlt" else "tiles")
    if render.integrator == "pssmlt" and mode != "progressive":
        raise unprocessable(
            ("mode",),
            "integrator pssmlt renders whole frames (its chains wander over every pixel): "
            "use mode progressive",
        )
    per_chunk = body.samples_per_chunk or DEFAULT_SAMPLES_PER_CHUNK[mode]
    job_id = secrets.token_hex(8)
    return JobSpec(
        job_id=job_id,
        name=body.name or f"{info['filename']} {render.width}x{render.height}",
        scene_id=body.scene_id,
        settings=dataclasses.asdict(render.replace(spp=spp_cap)),
        mode=mode,
        tile_size=body.tile_size,
        samples_per_chunk=min(per_chunk, spp_cap),
        spp_cap=spp_cap,
        time_limit=stop.time_limit,
        target_error=stop.target_error,
        spp_requested=stop.spp or spp_default,
        priority=body.priority,
        created_at=_farm(request).clock(),
        splatting=splatting,
        denoise=body.denoise,
    )


@router.post(
    "",
    response_model=JobStatus,
    status_code=status.HTTP_201_CREATED,
    dependencies=[Writer],
    responses=errors(400, 413, 429),
)
def create_job(request: Request, body: JobCreate) -> JobStatus:
    farm = _farm(request)
    spec = _spec(request, body)
    with farm.lock:
        active = sum(1 for j in farm.jobs.values() if j.state not in FINAL_STATES)
        limit = request.app.state.settings.max_active_jobs
        if active >= limit:
            raise HTTPException(
                status.HTTP_429_TOO_MANY_REQUESTS,
                f"{active} jobs are active, this farm's limit (FIIRAY_MAX_ACTIVE_JOBS); "
                "wait for one to finish or cancel one",
            )
        job = farm.submit(spec)
        return JobStatus(**farm.status(job))


@router.get("", response_model=list[JobStatus], dependencies=[Reader])
def list_jobs(request: Request) -> list[JobStatus]:
    farm = _farm(request)
    with farm.lock:
        jobs = sorted(farm.jobs.values(), key=lambda j: j.spec.created_at, reverse=True)
        return [JobStatus(**farm.status(j)) for j in jobs]


def _job_status(farm: Farm, job_id: str) -> dict[str, Any]:
    with farm.lock:
        job = farm.jobs.get(job_id)
        if job is None:
            raise HTTPException(status.HTTP_404_NOT_FOUND, f"no job {job_id}")
        return farm.status(job)


@router.get("/{job_id}", response_model=JobStatus, dependencies=[Reader], responses=errors(404))
def get_job(request: Request, job_id: str) -> JobStatus:
    return JobStatus(**_job_status(_farm(request), job_id))


def _act(request: Request, job_id: str, action: str) -> JobStatus:
    farm = _farm(request)
    with farm.lock:
        if job_id not in farm.jobs:
            raise HTTPException(status.HTTP_404_NOT_FOUND, f"no job {job_id}")
        try:
            job = getattr(farm, action)(job_id)
        except JobStateError as e:
            raise HTTPException(status.HTTP_409_CONFLICT, str(e)) from None
        return JobStatus(**farm.status(job))


@router.post(
    "/{job_id}/cancel",
    response_model=JobStatus,
    dependencies=[Writer],
    responses=errors(404, 409),
)
def cancel_job(request: Request, job_id: str) -> JobStatus:
    """Stop issuing chunks; workers abort the job's chunks within a few seconds."""
    return _act(request, job_id, "cancel")


@router.post(
    "/{job_id}/pause",
    response_model=JobStatus,
    dependencies=[Writer],
    responses=errors(404, 409),
)
def pause_job(request: Request, job_id: str) -> JobStatus:
    """Stop issuing chunks; the ones already out finish and merge."""
    return _act(request, job_id, "pause")


@router.post(
    "/{job_id}/resume",
    response_model=JobStatus,
    dependencies=[Writer],
    responses=errors(404, 409),
)
def resume_job(request: Request, job_id: str) -> JobStatus:
    return _act(request, job_id, "resume")


@router.delete(
    "/{job_id}",
    status_code=status.HTTP_204_NO_CONTENT,
    dependencies=[Writer],
    responses=errors(404),
)
def delete_job(request: Request, job_id: str) -> Response:
    """Cancel the job if it is active, then remove it and its images."""
    farm = _farm(request)
    with farm.lock:
        if job_id not in farm.jobs:
            raise HTTPException(status.HTTP_404_NOT_FOUND, f"no job {job_id}")
        farm.delete(job_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


Denoised = Annotated[
    bool,
    Query(description="The denoised image, for jobs submitted with denoise: true (else 409)"),
]


def _merged(
    request: Request,
    job_id: str,
    views: tuple[Callable[[Farm, str], T | None], Callable[[Farm, str], T | None]],
    denoised: bool,
) -> T:
    """What views[denoised] shows of a job's merged samples: 404 for an unknown job or none
    merged (or denoised) yet, 409 for a denoised image of a job without denoise, 503 when the
    denoiser failed."""
    farm = _farm(request)
    job = _job_status(farm, job_id)
    if denoised and not job["denoise"]:
        raise HTTPException(
            status.HTTP_409_CONFLICT,
            f"job {job_id} was not submitted with denoise: true; its raw image is denoised=false",
        )
    value = views[denoised](farm, job_id)
    if value is not None:
        return value
    if not denoised:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"job {job_id} has no merged samples yet")
    if job["denoise_error"]:
        raise HTTPException(
            status.HTTP_503_SERVICE_UNAVAILABLE,
            f"job {job_id}: denoising failed: {job['denoise_error']}; the raw image is served "
            "with denoised=false",
        )
    raise HTTPException(
        status.HTTP_404_NOT_FOUND, f"job {job_id} has no denoised image yet; it follows each merge"
    )


@router.get(
    "/{job_id}/image.png",
    dependencies=[Reader],
    response_class=Response,
    responses={**binary("image/png", "8-bit sRGB PNG"), **errors(404, 409, 503)},
)
def image_png(
    request: Request,
    job_id: str,
    exposure: Annotated[float, Query(ge=-30, le=30, description="Stops")] = 0.0,
    gamma: Annotated[
        float | None, Query(gt=0, le=10, description="Display gamma; omitted: the sRGB curve")
    ] = None,
    denoised: Denoised = False,
) -> Response:
    """The image so far, tone-mapped to 8 bits; denoised on request."""
    rgb = _merged(request, job_id, (Farm.image, Farm.denoised_image), denoised)
    data = encode_image(rgb, ".png", exposure, gamma)
    return Response(data, media_type="image/png", headers={"Cache-Control": "no-store"})


@router.get(
    "/{job_id}/image.exr",
    dependencies=[Reader],
    response_class=Response,
    responses={**binary("image/x-exr", "Linear float32 OpenEXR"), **errors(404, 409, 503)},
)
def image_exr(request: Request, job_id: str, denoised: Denoised = False) -> Response:
    """The image so far as linear float32 OpenEXR, with the job's AOVs as layers (Albedo.R/G/B,
    Normal.X/Y/Z, Depth.Z, Position.X/Y/Z, Emit.R/G/B); denoised on request, the raw image then
    kept as the Raw.R/G/B layer."""
    data = _merged(request, job_id, (Farm.exr, Farm.denoised_exr), denoised)
    return Response(
        data,
        media_type="image/x-exr",
        headers={"Content-Disposition": f'attachment; filename="{job_id}.exr"'},
    )


# One event of the stream. OpenAPI 3.1 has no schema for a stream's items (3.2's itemSchema),
# and tools that check event streams (schemathesis) read a text/event-stream schema per event.
EVENT_SCHEMA = {
    "type": "object",
    "description": "One event: its name, and its data as JSON",
    "required": ["event", "data"],
    "properties": {
        "event": {"enum": ["progress", "image", *sorted(FINAL_STATES)]},
        "data": {
            "type": "string",
            "contentMediaType": "application/json",
            "description": "A JobStatus; for `image`, an ImageEvent",
            "contentSchema": {
                "anyOf": [
                    {"$ref": "#/components/schemas/JobStatus"},
                    ImageEvent.model_json_schema(),
                ]
            },
        },
    },
}


def _known_job(request: Request, job_id: str) -> None:
    # A generator endpoint's body runs after the response has started (200, then an empty
    # stream and a logged exception), so an unknown job is answered 404 by this dependency,
    # which runs first.
    _job_status(_farm(request), job_id)


@router.get(
    "/{job_id}/events",
    response_class=EventSourceResponse,
    dependencies=[Reader, Depends(_known_job)],
    responses={
        200: {
            "description": "A text/event-stream",
            "content": {"text/event-stream": {"schema": EVENT_SCHEMA}},
        },
        **errors(404),
    },
)
async def job_events(request: Request, job_id: str) -> AsyncIterator[ServerSentEvent]:
    """Server-sent events: progress, image (the preview changed), finished, failed, cancelled.
    The stream starts with the current status and ends after the job's final event."""
    farm = _farm(request)
    queue = farm.events.subscribe(job_id)
    try:
        status_now = await asyncio.to_thread(_job_status, farm, job_id)
        yield ServerSentEvent(event="progress", data=status_now)
        if status_now["state"] in FINAL_STATES:
            yield ServerSentEvent(event=status_now["state"], data=status_now)
            return
        while not await request.is_disconnected():
            try:
                event = await asyncio.wait_for(queue.get(), KEEPALIVE_SECONDS)
            except TimeoutError:
                yield ServerSentEvent(event="progress", data=_job_status(farm, job_id))
                continue
            yield ServerSentEvent(event=event.kind, data=event.data)
            if event.kind in FINAL_STATES:
                return
    finally:
        farm.events.unsubscribe(queue)
