"""Install the add-on as an artist does (the extension's zip, into a fresh user folder), pick
fiiRay as the render engine, set the fiiray command in its preferences and press F12:

    BLENDER_USER_RESOURCES=DIR python bpy_extension.py ADDON.zip SCENE.blend FIIRAY OUT.exr \
        [FARM_URL TOKEN]

With a farm URL and token, the fiiRay panel's "Render on" is set to the farm.
"""

import sys

import bpy

addon_zip, blend, fiiray_command, output = sys.argv[1:5]
farm = sys.argv[5:7]
done = bpy.ops.extensions.package_install_files(
    filepath=addon_zip, repo="user_default", enable_on_install=True
)
assert done == {"FINISHED"}, done
module = "bl_ext.user_default.fiiray"
assert module in bpy.context.preferences.addons, list(bpy.context.preferences.addons.keys())
bpy.ops.wm.open_mainfile(filepath=blend)
preferences = bpy.context.preferences.addons[module].preferences
preferences.fiiray_path = fiiray_command
scene = bpy.context.scene
if farm:
    preferences.farm_url, preferences.farm_token = farm
    scene.fiiray.target = "FARM"
scene.render.engine = "FIIRAY"
scene.fiiray.samples = 8
bpy.ops.render.render()
settings = scene.render.image_settings
settings.file_format, settings.color_depth = "OPEN_EXR", "32"
bpy.data.images["Render Result"].save_render(output, scene=scene)
print("rendered with", scene.render.engine)
