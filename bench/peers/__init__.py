"""fiiRay measured against other renderers ("peers"): Mitsuba 3 and LuxCoreRender.

- :mod:`bench.peers.mitsuba_scene` converts a parsed fiiRay scene to a Mitsuba ``load_dict``
  dict, and :mod:`bench.peers.luxcore_scene` to LuxCore scene and render-config files, for what
  the renderers express exactly (:mod:`bench.peers.luxcore_render` renders those in a process
  of its own);
- :mod:`bench.peers.agreement` (``python -m bench.peers.agreement [--spp N]``) renders the
  Cornell boxes with each and writes bench/results/peers-agreement.md;
- :mod:`bench.peers.equal_time` (``python -m bench.peers.equal_time``) measures error against
  time on every scene they share and writes bench/results/peers.md.

The peers are optional dependencies: ``pip install -e .[peers]``.
"""
