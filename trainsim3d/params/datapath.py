"""Where data files are found: the search path for vehicles, routes, track models, profiles and
scenarios named by name or by relative path.

A reference such as ``vehicle = "c80"`` or ``route = "track/curve_r300.toml"`` is looked up in
these folders, in order, and the first file that exists wins, so user files come first:

1. the folder of the file that names it (the scenario's own folder), when there is one;
2. each folder of the environment variable ``TRAINSIM3D_PATH`` (separated by ``os.pathsep``:
   ``:`` on Linux and macOS, ``;`` on Windows);
3. the data shipped with trainsim3d (the ``vehicles/``, ``track/`` and ``scenarios/`` folders of
   the repository, installed inside the package as ``trainsim3d/_data/``).

In each folder ``F`` a name ``N`` of kind ``K`` (``vehicles``, ``track`` or ``scenarios``) is
tried as ``F/K/N.toml`` and then ``F/N.toml``; a relative path ``P`` (one with a suffix or a
folder part) as ``F/K/P`` and then ``F/P``. An absolute path is taken as it is. So a folder on
the path may be laid out like the shipped data (``vehicles/``, ``track/``, ``scenarios/``) or
hold the files directly.

Shipped data: an installed wheel carries it in ``trainsim3d/_data/`` (found through
:mod:`importlib.resources`); a source checkout or an editable install reads the folders at the
checkout's root, beside the ``trainsim3d`` package.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from trainsim3d.errors import InputError

ENV_VAR = "TRAINSIM3D_PATH"
KINDS = ("vehicles", "track", "scenarios")


def shipped_data_dir() -> Path:
    """Root of the data shipped with trainsim3d (holding ``vehicles/``, ``track/``, ``scenarios/``).

    The package's ``_data`` folder when installed from a wheel, else the root of the source
    checkout that holds the ``trainsim3d`` package (editable install or plain checkout).
    """
    package = resources.files("trainsim3d")
    installed = package / "_data"
    if isinstance(installed, Path) and installed.is_dir():
        return installed
    checkout = Path(str(package)).resolve().parent
    if (checkout / "pyproject.toml").is_file() and (checkout / "vehicles").is_dir():
        return checkout
    raise InputError(f"{package}: trainsim3d's shipped data is missing (no _data folder in the "
                     "package and no source checkout around it); reinstall trainsim3d")


def env_dirs() -> tuple[Path, ...]:
    """The folders named by ``$TRAINSIM3D_PATH``, in order; a named folder must exist."""
    out = []
    for entry in os.environ.get(ENV_VAR, "").split(os.pathsep):
        if not entry.strip():
            continue
        folder = Path(entry).expanduser()
        if not folder.is_dir():
            raise InputError(f"${ENV_VAR}: '{entry}' is not a folder; expected folders "
                             f"separated by '{os.pathsep}'")
        out.append(folder)
    return tuple(out)


def search_dirs(*, base: str | Path | None = None) -> tuple[Path, ...]:
    """The search path: *base* (the naming file's folder), ``$TRAINSIM3D_PATH``, shipped data."""
    head = (Path(base),) if base is not None else ()
    return head + env_dirs() + (shipped_data_dir(),)


def _check_kind(kind: str) -> None:
    if kind not in KINDS:
        raise InputError(f"unknown data kind '{kind}'; valid: {', '.join(KINDS)}")


def find_data_file(kind: str, reference: str | Path, *, base: str | Path | None = None,
                   suffix: str = ".toml") -> Path | None:
    """The first file on the search path for *reference* (a name or a path), or ``None``.

    A reference without a suffix and without a folder part is a name and gets *suffix*.
    """
    _check_kind(kind)
    ref = Path(reference)
    if ref.is_absolute():
        return ref if ref.is_file() else None
    if not ref.suffix and len(ref.parts) == 1:
        ref = Path(f"{ref}{suffix}")
    for folder in search_dirs(base=base):
        for candidate in (folder / kind / ref, folder / ref):
            if candidate.is_file():
                return candidate
    return None


def data_folders(kind: str, *, base: str | Path | None = None) -> tuple[Path, ...]:
    """The existing ``K/`` folders (``vehicles/``, ``track/``, ...) along the search path."""
    _check_kind(kind)
    return tuple(f / kind for f in search_dirs(base=base) if (f / kind).is_dir())


def data_names(kind: str, *, suffix: str = ".toml", base: str | Path | None = None) -> list[str]:
    """Sorted names (file stems) of the *kind* files along the search path."""
    names = {p.stem for folder in data_folders(kind, base=base) for p in folder.glob(f"*{suffix}")}
    return sorted(names)


def describe_search(*, base: str | Path | None = None) -> str:
    """The folders of the search path, as one line for error messages."""
    return ", ".join(str(f) for f in search_dirs(base=base))


__all__ = ["ENV_VAR", "KINDS", "data_folders", "data_names", "describe_search", "env_dirs",
           "find_data_file", "search_dirs", "shipped_data_dir"]
