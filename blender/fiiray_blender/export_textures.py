"""Blender images and texture nodes as fiiRay <texture> elements; image files copied into the
scene folder (packed and generated images written out), so the folder is self-contained."""

from __future__ import annotations

import math
import re
import shutil
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import bpy

from . import xml_scene
from .node_graph import constant, linked_output
from .report import ExportReport
from .unique_names import UniqueNames
from .xml_scene import SceneDocument

EXTENSIONS = {
    "PNG": ".png",
    "JPEG": ".jpg",
    "OPEN_EXR": ".exr",
    "OPEN_EXR_MULTILAYER": ".exr",
    "HDR": ".hdr",
    "TIFF": ".tif",
    "TARGA": ".tga",
    "TARGA_RAW": ".tga",
    "BMP": ".bmp",
    "WEBP": ".webp",
}
LINEAR_SPACES = ("Non-Color", "Linear", "Linear Rec.709", "Linear CIE-XYZ E", "Raw", "Generic Data")
WRAPS = {"REPEAT": "repeat", "EXTEND": "clamp", "MIRROR": "mirror", "CLIP": "clamp"}


@dataclass(frozen=True)
class TextureRef:
    """A parameter given by a texture declared in the scene's <textures>."""

    name: str


Value = float | tuple[float, float, float] | TextureRef


def safe_name(name: str) -> str:
    """A file name made of the name's portable characters."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "unnamed"


class TextureExporter:
    def __init__(self, document: SceneDocument, folder: Path, report: ExportReport) -> None:
        self.document, self.folder, self.report = document, folder, report
        self._files: dict[str, str] = {}  # image name -> path in the scene folder
        self._textures: dict[tuple, str] = {}
        self._names = UniqueNames()
        self._vertex_color: TextureRef | None = None

    def image_file(self, image: bpy.types.Image, where: str) -> str | None:
        """The image's path inside the scene folder, copying or writing it there once."""
        if image.name in self._files:
            return self._files[image.name]
        if image.source not in ("FILE", "GENERATED"):
            self.report.warn(
                f"{where}: image '{image.name}' is a {image.source.lower()} "
                f"(not supported); not used"
            )
            return None
        ext = EXTENSIONS.get(image.file_format, ".png")
        relative = f"textures/{safe_name(Path(image.name).stem)}{ext}"
        while relative in self._files.values():
            relative = relative.replace(ext, "_" + ext)
        target = self.folder / relative
        target.parent.mkdir(parents=True, exist_ok=True)
        source = (
            Path(bpy.path.abspath(image.filepath, library=image.library))
            if image.filepath
            else None
        )
        if image.packed_file is not None:
            target.write_bytes(image.packed_file.data)
        elif (
            image.source == "FILE"
            and not image.is_dirty
            and source is not None
            and source.is_file()
        ):
            shutil.copyfile(source, target)
        elif image.has_data or image.source == "GENERATED":
            image.save(filepath=str(target))
        else:
            self.report.warn(
                f"{where}: image file '{image.filepath}' of '{image.name}' is missing; not used"
            )
            return None
        self._files[image.name] = relative
        return relative

    def unique_name(self, name: str) -> str:
        return self._names(safe_name(name))

    def vertex_color(self) -> TextureRef:
        """The scene's one `vertexColor` texture: each mesh's render colour attribute."""
        if self._vertex_color is None:
            name = self.unique_name("vertex-color")
            ET.SubElement(
                self.document.section("textures"), "texture", type="vertexColor", name=name
            )
            self._vertex_color = TextureRef(name)
        return self._vertex_color

    def image_texture(self, node: bpy.types.Node, channel: str, where: str) -> TextureRef | None:
        """The Image Texture node `node`, read as `channel` (rgb, r, g, b or a)."""
        image = node.image
        if image is None:
            self.report.warn(
                f"{where}: image texture node '{node.name}' has no image; used its socket's value"
            )
            return None
        mapping = self._mapping(node, where)
        key = (
            image.name,
            image.colorspace_settings.name,
            node.interpolation,
            node.extension,
            channel,
            mapping,
        )
        if key in self._textures:
            return TextureRef(self._textures[key])
        path = self.image_file(image, where)
        if path is None:
            return None
        space = image.colorspace_settings.name
        color_space = (
            "linear" if space in LINEAR_SPACES or image.is_float and space != "sRGB" else "srgb"
        )
        if space not in LINEAR_SPACES and space != "sRGB":
            self.report.warn(
                f"{where}: image '{image.name}' is in colour space '{space}'; read as sRGB"
            )
        if node.extension == "CLIP":
            self.report.warn(f"{where}: image '{image.name}' extension Clip is exported as Extend")
        if node.projection != "FLAT":
            self.report.warn(
                f"{where}: image texture '{node.name}' projection {node.projection} "
                f"is exported as flat uv"
            )
        name = self.unique_name(Path(image.name).stem + ("" if channel == "rgb" else f".{channel}"))
        element = ET.SubElement(
            self.document.section("textures"),
            "texture",
            type="image",
            name=name,
            path=path,
            colorSpace=color_space,
        )
        xml_scene.text(
            element, "filter", "nearest" if node.interpolation == "Closest" else "trilinear"
        )
        xml_scene.text(element, "wrap", WRAPS[node.extension])
        if channel != "rgb":
            xml_scene.text(element, "channel", channel)
        for tag, value, default in zip(
            ("scaleU", "scaleV", "rotation", "offsetU", "offsetV"),
            mapping,
            (1, 1, 0, 0, 0),
            strict=True,
        ):
            if value != default:
                xml_scene.text(element, tag, float(value))
        self._textures[key] = name
        return TextureRef(name)

    def _mapping(
        self, node: bpy.types.Node, where: str
    ) -> tuple[float, float, float, float, float]:
        """(scaleU, scaleV, rotation in degrees, offsetU, offsetV) from a Mapping node
        on the uvs."""
        source = linked_output(node.inputs["Vector"])
        if source is None:
            return (1.0, 1.0, 0.0, 0.0, 0.0)
        feeder = source.node
        if feeder.bl_idname == "ShaderNodeMapping":
            inputs = feeder.inputs
            if feeder.vector_type != "POINT" or any(
                linked_output(inputs[n]) is not None
                for n in ("Location", "Rotation", "Scale")
                if n in inputs
            ):
                self.report.warn(
                    f"{where}: mapping node '{feeder.name}' "
                    f"is not a constant Point mapping; ignored"
                )
                return (1.0, 1.0, 0.0, 0.0, 0.0)
            loc, rot, scale = (constant(inputs[n]) for n in ("Location", "Rotation", "Scale"))
            if abs(rot[0]) > 1e-6 or abs(rot[1]) > 1e-6:
                self.report.warn(
                    f"{where}: mapping node '{feeder.name}' rotates about x or y; only z is kept"
                )
            self._check_uv_source(feeder.inputs["Vector"], where)
            return (scale[0], scale[1], math.degrees(rot[2]), loc[0], loc[1])
        self._check_uv_source(node.inputs["Vector"], where)
        return (1.0, 1.0, 0.0, 0.0, 0.0)

    def _check_uv_source(self, socket: bpy.types.NodeSocket, where: str) -> None:
        source = linked_output(socket)
        if source is None:
            return
        if source.node.bl_idname == "ShaderNodeUVMap" or (
            source.node.bl_idname == "ShaderNodeTexCoord" and source.name == "UV"
        ):
            return
        self.report.warn(
            f"{where}: texture coordinates from '{source.node.name}' ({source.name}) "
            f"are not supported; the uvs are used"
        )
