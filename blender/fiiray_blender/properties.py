"""fiiRay's settings that Blender has no equivalent for: per scene, and the add-on's preferences."""

from __future__ import annotations

import bpy

INTEGRATORS = [
    ("path", "Path", "Path tracing with next-event estimation and MIS"),
    ("bidir", "Bidirectional", "Bidirectional path tracing with MIS"),
    ("simple", "Simple", "Pure path tracing: light only when a path hits it"),
    ("light", "Light tracing", "Paths start on lights and connect to the camera"),
    ("pssmlt", "Metropolis", "Primary-sample-space Metropolis light transport"),
]


class FiiraySceneSettings(bpy.types.PropertyGroup):
    integrator: bpy.props.EnumProperty(name="Integrator", items=INTEGRATORS, default="path")  # type: ignore[valid-type]
    seed: bpy.props.IntProperty(name="Seed", min=0, default=0)  # type: ignore[valid-type]
    samples: bpy.props.IntProperty(  # type: ignore[valid-type]
        name="Samples", min=0, default=0, description="Samples per pixel; 0: Cycles' render samples"
    )
    target: bpy.props.EnumProperty(  # type: ignore[valid-type]
        name="Render on",
        items=[
            ("LOCAL", "This machine", "The local fiiray command"),
            ("FARM", "Farm", "The farm in the preferences"),
        ],
        default="LOCAL",
    )


class FiirayPreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    fiiray_path: bpy.props.StringProperty(  # type: ignore[valid-type]
        name="fiiray command",
        subtype="FILE_PATH",
        default="",
        description="Empty: 'fiiray' on PATH",
    )
    farm_url: bpy.props.StringProperty(name="Farm URL", default="http://localhost:8000")  # type: ignore[valid-type]
    farm_token: bpy.props.StringProperty(name="API token", subtype="PASSWORD", default="")  # type: ignore[valid-type]

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.prop(self, "fiiray_path")
        layout.prop(self, "farm_url")
        layout.prop(self, "farm_token")
