"""Reference data copied into the repository says where it comes from and under which licence."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ORIGIN_FOLDERS = sorted(p for p in (ROOT / "tests" / "data").iterdir() if p.is_dir()) + [
    ROOT / "vehicles" / "profiles", ROOT / "track" / "profiles"]


@pytest.mark.parametrize("folder", ORIGIN_FOLDERS, ids=lambda p: str(p.relative_to(ROOT)))
def test_each_data_folder_names_origin_and_licence(folder):
    readme = folder / "README.md"
    assert readme.is_file(), f"{folder.relative_to(ROOT)}: no README.md"
    text = readme.read_text(encoding="utf-8")
    assert "licen" in text.lower(), f"{readme.relative_to(ROOT)}: names no licence"
    # every data file or package of the folder is named in its README (none without an origin)
    for path in sorted(folder.iterdir()):
        if path.name != "README.md" and not path.name.startswith((".", "__")):
            assert path.name in text or path.stem in text, f"{readme}: does not name {path.name}"
