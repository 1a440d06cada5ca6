"""fiiRay measured against other renderers ("peers"), starting with Mitsuba 3.

- :mod:`bench.peers.mitsuba_scene` converts a parsed fiiRay scene to a Mitsuba ``load_dict``
  dict, for what both renderers express exactly;
- :mod:`bench.peers.agreement` (``python -m bench.peers.agreement [--spp N]``) renders the
  Cornell boxes with both and writes bench/results/peers-agreement.md.

Mitsuba is an optional dependency: ``pip install -e .[peers]``.
"""
