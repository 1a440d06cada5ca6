"""Import Mitsuba 2/3 scene files into fiiRay's scene model.

``fiiray.load_scene`` recognises a Mitsuba scene by its root ``<scene version="3.0.0">`` (a
version with a dot) and comes here; the result is the same
:class:`~fiiray.scene_loader.SceneDescription` a fiiRay scene file gives, built by the same
``build_scene``. docs/mitsuba.md lists what is imported and how each plugin maps.

Modules: :mod:`.xml_reader` (includes, defaults, $parameters, search paths), :mod:`.values`
(numbers, colours, transforms), :mod:`.spectra` (spectra to RGB as Mitsuba's RGB variants),
:mod:`.plugin` (a plugin's properties), :mod:`.shapes`, :mod:`.tessellation`, :mod:`.bsdfs`,
:mod:`.textures`, :mod:`.emitters`, :mod:`.sensors` and :mod:`.importer`, which ties them
together.
"""

from fiiray.mitsuba.importer import import_mitsuba_scene

__all__ = ["import_mitsuba_scene"]
