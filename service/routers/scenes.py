"""/api/v1/scenes: upload scene bundles, list them, hand them to workers."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Annotated

from fastapi import APIRouter, File, HTTPException, Request, Response, UploadFile, status
from fastapi.responses import FileResponse

from fiiray.bundles import BundleError
from fiiray.service.api_document import binary, errors
from fiiray.service.auth import READ, SUBMIT, WORKER
from fiiray.service.models import SceneInfo
from fiiray.service.names import control_character_problem
from fiiray.service.scene_store import SceneStore
from fiiray.service.validation_errors import unprocessable

router = APIRouter(prefix="/api/v1/scenes", tags=["scenes"])


def _store(request: Request) -> SceneStore:
    return request.app.state.scenes


@router.post(
    "",
    response_model=SceneInfo,
    status_code=status.HTTP_201_CREATED,
    dependencies=[SUBMIT.depends],
    responses={
        200: {"model": SceneInfo, "description": "The same bundle was uploaded before"},
        **errors(400, 413, 415),
    },
)
def upload_scene(
    request: Request,
    response: Response,
    file: Annotated[
        UploadFile, File(description="A .zip or .tar.gz of a scene folder, or a scene .xml")
    ],
) -> SceneInfo:
    """Store a scene bundle; it must unpack safely and load, or the answer says why not."""
    settings = request.app.state.settings
    problem = control_character_problem("file: the filename", file.filename or "")
    if problem:
        raise unprocessable(("file",), problem)
    with tempfile.TemporaryDirectory(prefix="upload-", dir=settings.data_dir) as folder:
        saved = Path(folder) / "bundle"
        size = 0
        with open(saved, "wb") as out:
            while block := file.file.read(1 << 20):
                size += len(block)
                if size > settings.max_upload_bytes:
                    raise HTTPException(
                        status.HTTP_413_CONTENT_TOO_LARGE,
                        f"upload '{file.filename}' is larger than {settings.max_upload_bytes:,} "
                        "bytes (setting FIIRAY_MAX_UPLOAD_BYTES)",
                    )
                out.write(block)
        try:
            info, created = _store(request).add(saved, file.filename or "bundle")
        except BundleError as e:
            if e.status == status.HTTP_422_UNPROCESSABLE_CONTENT:
                raise unprocessable(("file",), str(e)) from None
            raise HTTPException(e.status, str(e)) from None
        finally:
            shutil.rmtree(folder, ignore_errors=True)
    if not created:
        response.status_code = status.HTTP_200_OK
    return SceneInfo(**info)


@router.get("", response_model=list[SceneInfo], dependencies=[READ.depends])
def list_scenes(request: Request) -> list[SceneInfo]:
    return [SceneInfo(**i) for i in _store(request).list()]


@router.get(
    "/{scene_id}", response_model=SceneInfo, dependencies=[READ.depends], responses=errors(404)
)
def get_scene(request: Request, scene_id: str) -> SceneInfo:
    info = _store(request).get(scene_id)
    if info is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"no scene {scene_id}")
    return SceneInfo(**info)


@router.get(
    "/{scene_id}/bundle",
    dependencies=[WORKER.depends],
    response_class=FileResponse,
    responses={**binary("application/octet-stream", "The bundle as uploaded"), **errors(404)},
)
def get_bundle(request: Request, scene_id: str) -> FileResponse:
    """The bundle as uploaded, for workers (its SHA-256 starts with the scene id)."""
    path = _store(request).bundle_path(scene_id)
    if path is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"no scene {scene_id}")
    return FileResponse(path, media_type="application/octet-stream", filename=f"{scene_id}.bundle")
