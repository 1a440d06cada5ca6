"""Turn a Mitsuba scene (a Node tree from :mod:`fiiray.mitsuba.xml_reader`) into fiiRay's
:class:`~fiiray.scene_loader.SceneDescription`, which ``build_scene`` builds like any other.

The plugins map one kind per module: :mod:`.shapes`, :mod:`.bsdfs`, :mod:`.textures`,
:mod:`.emitters` and :mod:`.sensors` (camera, film, sampler, integrator).
"""

from __future__ import annotations

import logging
import os
import re
from pathlib import Path

import numpy as np

from fiiray.errors import SceneError, did_you_mean
from fiiray.mitsuba.plugin import Plugin
from fiiray.mitsuba.xml_reader import Node, find_on_search_path, read_mitsuba_file
from fiiray.safe_xml import XmlElement
from fiiray.scene_loader import (
    CameraSpec,
    EnvironmentImage,
    InstanceSpec,
    LightSpec,
    MaterialSpec,
    MeshSpec,
    Origin,
    SceneDescription,
    TextureSpec,
    dependency_order,
)
from fiiray.settings import RenderSettings

__all__ = ["MitsubaImporter", "import_mitsuba_scene"]

logger = logging.getLogger("fiiray.mitsuba")

TOP_LEVEL = ("shape", "bsdf", "texture", "emitter", "sensor", "integrator")
UNSUPPORTED_TOP_LEVEL = {
    "medium": "participating media are not supported by fiiRay",
    "phase": "participating media (phase functions) are not supported by fiiRay",
    "volume": "volume grids are not supported by fiiRay",
}


class MitsubaImporter:
    def __init__(self, path: Path, root_folder: Path) -> None:
        self.path = path
        self.file = os.fspath(path)
        self.root_folder = root_folder
        self.ids: dict[str, Node] = {}
        self.warnings: list[str] = []
        self.files: list[str] = []
        self.materials: dict[str, MaterialSpec] = {}
        self.textures: dict[str, TextureSpec] = {}
        self.meshes: dict[str, MeshSpec] = {}
        self.instances: list[InstanceSpec] = []
        self.lights: list[LightSpec] = []
        self.environment: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.environment_image: EnvironmentImage | None = None
        self.environment_node: Node | None = None
        self.camera: CameraSpec | None = None
        self.settings = RenderSettings()
        self.settings_values: dict[str, object] = {}
        self.integrator_node: Node | None = None
        self.search: list[Path] = []
        # Caches: one fiiRay object per Mitsuba node (a bsdf used by many shapes is one material).
        self.material_of: dict[int, str] = {}
        self.texture_of: dict[tuple[int, str], str] = {}
        self.mesh_cache: dict[tuple[object, ...], str] = {}
        self.groups: dict[int, list[tuple[str, str, np.ndarray]]] = {}
        self._names: set[str] = set()

    # ---- helpers -----------------------------------------------------------------------

    def origin(self, node: Node) -> Origin:
        return Origin(node.file, node.where())

    def warn(self, node: Node | None, message: str) -> None:
        text = f"{self.origin(node)}: {message}" if node is not None else f"{self.file}: {message}"
        if text not in self.warnings:
            self.warnings.append(text)
            logger.warning("%s", text)

    def unique_name(self, node: Node, fallback: str) -> str:
        base = node.attrib.get("id") or fallback
        base = re.sub(r"\s+", "_", base) or fallback
        name, n = base, 1
        while name in self._names:
            n += 1
            name = f"{base}-{n}"
        self._names.add(name)
        return name

    def resolve(self, ref: Node) -> Node:
        """The plugin a ``<ref id="..."/>`` names."""
        if ref.tag != "ref":
            return ref
        for name in ref.attrib:
            if name not in ("id", "name"):
                raise ref.error(f"unknown attribute '{name}' on <ref>; it takes id and name")
        if "id" not in ref.attrib:
            raise ref.error('<ref> needs id="..." naming an object declared with that id')
        target = self.ids.get(ref.attrib["id"])
        if target is None:
            hint = did_you_mean(ref.attrib["id"], self.ids)
            raise ref.error(
                f"no object has the id '{ref.attrib['id']}'; {hint}declare it with "
                f'id="{ref.attrib["id"]}"'
            )
        return target

    def plugin_file(self, plugin: Plugin, what: str) -> tuple[Path, Path, Node]:
        """(path to open, resolved path, the element naming it) of the file a plugin's required
        `filename` names, looked up along the scene's search folders and listed among the
        scene's files."""
        raw = plugin.string("filename")
        if raw is None:
            raise plugin.node.error(
                f'{plugin.describe()} needs <string name="filename" value="..."/>'
            )
        where = plugin.property_node("filename") or plugin.node
        candidate, resolved = find_on_search_path(
            raw, where, what, self.search, self.root_folder, self.path.parent
        )
        if os.fspath(candidate) not in self.files:
            self.files.append(os.fspath(candidate))
        return candidate, resolved, where

    # ---- the document ------------------------------------------------------------------

    def register_ids(self, root: Node) -> None:
        for node in root.iter():
            if node is root or "id" not in node.attrib or node.tag == "ref":
                continue
            ident = node.attrib["id"]
            if ident in self.ids:
                first = self.ids[ident]
                raise node.error(
                    f"the id '{ident}' is already used ({first.file}, line {first.line}); "
                    "give each object a unique id"
                )
            self.ids[ident] = node

    def run(self, root: Node, version: str) -> SceneDescription:
        from fiiray.mitsuba import bsdfs, emitters, sensors, shapes, textures

        self.register_ids(root)
        sensor_nodes: list[Node] = []
        for node in root.children:
            if node.tag in UNSUPPORTED_TOP_LEVEL:
                raise node.error(f"<{node.tag}>: {UNSUPPORTED_TOP_LEVEL[node.tag]}")
            if node.tag not in TOP_LEVEL:
                if node.tag in ("film", "sampler", "rfilter"):
                    raise node.error(f"<{node.tag}> belongs inside the <sensor>; move it there")
                raise node.error(
                    f"unknown element <{node.tag}> in <scene>; a Mitsuba scene holds: "
                    f"{', '.join(TOP_LEVEL)} (and default, path, include)"
                )
        for node in root.children:
            if node.tag == "shape":
                if node.attrib.get("type") == "shapegroup":
                    continue  # placed by instances only
                shapes.import_shape(self, node)
            elif node.tag == "emitter":
                emitters.import_emitter(self, node)
            elif node.tag == "sensor":
                sensor_nodes.append(node)
            elif node.tag == "integrator":
                if self.integrator_node is not None:
                    raise node.error("the scene has two <integrator>s; keep one")
                self.integrator_node = node
            elif node.tag == "bsdf":
                bsdfs.import_bsdf(self, node)  # declared for <ref>s; checked even if unused
            elif node.tag == "texture":
                textures.declared_texture(self, node)
        if len(sensor_nodes) > 1:
            self.warn(sensor_nodes[1], "the scene has several sensors; fiiRay renders the first")
        self.camera = sensors.import_sensor(self, sensor_nodes[0] if sensor_nodes else None, root)
        sensors.import_integrator(self, self.integrator_node)
        self.settings = RenderSettings(**self.settings_values)  # type: ignore[arg-type]
        if not self.instances:
            self.warn(None, "the scene has no shapes; the image shows only the environment")
        if (
            not self.lights
            and self.environment_image is None
            and not any(self.environment)
            and not any(spec.type == "emitter" for spec in self.materials.values())
        ):
            self.warn(None, "the scene has no emitter; the image will be black")
        ordered = dependency_order(self.materials)
        assert self.camera is not None
        return SceneDescription(
            path=self.path,
            version=int(version.split(".")[0]),
            settings=self.settings,
            camera=self.camera,
            environment=self.environment,
            environment_origin=(
                self.origin(self.environment_node)
                if self.environment_node is not None
                else Origin(self.file)
            ),
            materials=ordered,
            meshes=self.meshes,
            instances=self.instances,
            lights=self.lights,
            textures=self.textures,
            environment_image=self.environment_image,
            warnings=self.warnings,
            files=self.files,
            format="mitsuba",
        )


def import_mitsuba_scene(
    path: Path, document: XmlElement, root_folder: Path, parameters: dict[str, str]
) -> SceneDescription:
    """A Mitsuba scene file's SceneDescription (``document``: the parsed file)."""
    read = read_mitsuba_file(path, document, root_folder, parameters)
    importer = MitsubaImporter(path, root_folder)
    importer.search = read.search
    importer.files.extend(read.files)
    try:
        return importer.run(read.root, read.version)
    except RecursionError:
        raise SceneError(
            "the scene nests plugins too deeply (or a <ref> refers to an object containing "
            "it); flatten it",
            file=path,
        ) from None
