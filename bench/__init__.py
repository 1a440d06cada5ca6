"""fiiRay benchmarks: `python -m bench [--quick]` from the repository root.

Writes bench/results/results.md and PNG plots next to it; scratch files (cached references) go to
bench/results/tmp/, which git ignores.
"""
