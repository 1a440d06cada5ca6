"""Messages as a bundle's sender sees them: paths inside the bundle relative to it, no other."""

from __future__ import annotations

from pathlib import Path

from fiiray.bundle_messages import OUTSIDE, TOP_FOLDER, relative_to_bundle

ROOT = Path("/srv/farm/scenes/.incoming-abc/files")


def test_paths_inside_the_bundle_become_member_names_quoted_or_not() -> None:
    message = f"cannot open '{ROOT}/meshes/a b.ply' (looked in {ROOT}/meshes)"
    assert relative_to_bundle(message, ROOT) == "cannot open 'meshes/a b.ply' (looked in meshes)"


def test_the_bundle_root_itself_is_named_not_shown() -> None:
    message = f"paths are relative to the scene file's folder ({ROOT}); must be inside {ROOT}: x"
    assert relative_to_bundle(message, ROOT) == (
        f"paths are relative to the scene file's folder ({TOP_FOLDER}); must be inside "
        f"{TOP_FOLDER}: x"
    )


def test_other_absolute_paths_go_but_the_senders_own_quoted_text_stays() -> None:
    message = "'/proc/self/cwd/x.ply' leads outside the scene's folder (to /home/farm/x.ply)"
    assert relative_to_bundle(message, ROOT) == (
        f"'/proc/self/cwd/x.ply' leads outside the scene's folder (to {OUTSIDE})"
    )
    assert str(ROOT.parent) not in relative_to_bundle(f'File "{ROOT.parent}/x.py"', ROOT)


def test_text_that_only_looks_like_paths_is_left_alone() -> None:
    message = "pixels / samples, and/or 1/2 of http://host/api"
    assert relative_to_bundle(message, ROOT) == message
