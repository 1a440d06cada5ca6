"""Render a .blend on a farm through the add-on, cancelling as soon as the job runs (what Esc
does in Blender): `python bpy_farm_cancel.py SCENE.blend URL TOKEN OUT.exr`."""

import sys
import tempfile
from pathlib import Path

import bpy
from fiiray_blender import register
from fiiray_blender.export_via_render import export_with_render_settings
from fiiray_blender.farm_client import FarmError
from fiiray_blender.render_job import RenderTarget, render_exported

blend, url, token, output = sys.argv[1:5]
register()
bpy.ops.wm.open_mainfile(filepath=blend)
with tempfile.TemporaryDirectory() as folder:
    exported = export_with_render_settings(bpy.context.scene, Path(folder), spp=100000)
    started = []
    try:
        render_exported(
            exported.scene_file,
            Path(output),
            RenderTarget(farm=url, token=token),
            progress=started.append,
            cancelled=lambda: bool(started),
        )
    except FarmError as e:
        print(e)
