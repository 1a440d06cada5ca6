"""fiiRay: a physically based path tracer.

scene = fiiray.load_scene("scenes/cornell-box/cornell-box.xml")
image = fiiray.render(scene, spp=64)
fiiray.write_image("cornell.png", image)
"""

from importlib.metadata import version

from fiiray import colour
from fiiray._native import CancelToken, RenderCancelled
from fiiray.denoise import DenoiseError, denoise, denoise_buffers
from fiiray.errors import SceneError
from fiiray.imageio import read_image, write_image
from fiiray.render import ChunkBuffers, render, render_chunk
from fiiray.render_output import write_render
from fiiray.scene_loader import Scene, load_scene
from fiiray.settings import RenderSettings

__version__ = version("fiiray")

__all__ = [
    "CancelToken",
    "ChunkBuffers",
    "DenoiseError",
    "RenderCancelled",
    "RenderSettings",
    "Scene",
    "SceneError",
    "colour",
    "denoise",
    "denoise_buffers",
    "load_scene",
    "read_image",
    "render",
    "render_chunk",
    "write_image",
    "write_render",
    "__version__",
]
