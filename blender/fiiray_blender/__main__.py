"""Headless use from any Python that has bpy:

python -m fiiray_blender export SCENE.blend -o DIR [--spp N]
python -m fiiray_blender render SCENE.blend -o OUT.exr [--farm URL --token T] [--spp N]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import bpy

from . import register
from .engine import FiirayRenderEngine
from .export_via_render import export_with_render_settings
from .render_job import RenderTarget


def _open(blend: Path) -> bpy.types.Scene:
    if not blend.is_file():
        raise SystemExit(f"error: {blend} does not exist")
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    return bpy.context.scene


def _print_report(report) -> None:
    for warning in report.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    for error in report.errors:
        print(f"error: {error}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m fiiray_blender", allow_abbrev=False)
    sub = parser.add_subparsers(dest="command", required=True)
    export = sub.add_parser("export", help="export a .blend file as a fiiRay scene folder")
    export.add_argument("blend", type=Path)
    export.add_argument("-o", "--output", type=Path, required=True, help="scene folder to write")
    export.add_argument("--spp", type=int, help="samples per pixel (default: the scene's)")
    render = sub.add_parser("render", help="render a .blend file with fiiRay")
    render.add_argument("blend", type=Path)
    render.add_argument("-o", "--output", type=Path, required=True, help="image to write (.exr)")
    render.add_argument("--spp", type=int, help="samples per pixel (default: the scene's)")
    render.add_argument("--farm", metavar="URL", help="render on this farm instead of locally")
    render.add_argument(
        "--token", default=os.environ.get("FIIRAY_API_TOKEN", ""), help="the farm's API token"
    )
    render.add_argument(
        "--fiiray", default=os.environ.get("FIIRAY_COMMAND", ""), help="the local fiiray command"
    )
    render.add_argument(
        "--threads", type=int, default=0, help="local render threads (0: every core)"
    )
    args = parser.parse_args(argv)

    register()
    scene = _open(args.blend)
    if args.command == "export":
        result = export_with_render_settings(scene, args.output, args.spp)
        _print_report(result.report)
        if result.report.errors:
            return 1
        print(
            f"exported {result.objects} objects, {result.meshes} meshes, "
            f"{result.triangles} triangles "
            f"to {result.scene_file} in {result.seconds:.2f} s"
        )
        return 0

    if args.output.suffix.lower() != ".exr":
        raise SystemExit("error: -o must name an .exr file")
    FiirayRenderEngine.target_override = RenderTarget(
        args.fiiray, args.farm or "", args.token, args.threads
    )
    FiirayRenderEngine.spp_override = args.spp
    scene.render.engine = FiirayRenderEngine.bl_idname
    bpy.ops.render.render()
    for error in FiirayRenderEngine.last_errors:
        print(f"error: {error}", file=sys.stderr)
    if FiirayRenderEngine.last_errors:
        return 1
    settings = scene.render.image_settings
    settings.file_format, settings.color_depth = "OPEN_EXR", "32"
    bpy.data.images["Render Result"].save_render(str(args.output), scene=scene)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
