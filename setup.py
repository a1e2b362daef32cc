"""Build step of trainsim3d (everything else is in pyproject.toml).

The data users need lives at the repository root (``vehicles/``, ``track/``, ``scenarios/``);
a wheel ships these folders inside the package as ``trainsim3d/_data/``, where
``trainsim3d.params.datapath`` finds them through importlib.resources. An editable install
copies nothing: it reads the folders of the checkout itself.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
DATA_FOLDERS = ("vehicles", "track", "scenarios")


def data_files() -> list[Path]:
    """Every file of the data folders, relative to the repository root (no caches)."""
    out = []
    for name in DATA_FOLDERS:
        for path in sorted((ROOT / name).rglob("*")):
            if path.is_file() and "__pycache__" not in path.parts:
                out.append(path.relative_to(ROOT))
    return out


class BuildPyWithData(build_py):
    """``build_py`` that also copies the data folders to ``trainsim3d/_data/`` in the build."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return
        shipped = Path(self.build_lib, "trainsim3d", "_data")
        shutil.rmtree(shipped, ignore_errors=True)  # no file of an earlier build stays behind
        for relative in data_files():
            target = shipped / relative
            self.mkpath(str(target.parent))
            self.copy_file(str(ROOT / relative), str(target))


setup(cmdclass={"build_py": BuildPyWithData})
