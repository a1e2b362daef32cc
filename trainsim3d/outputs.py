"""Output paths: checked before the work starts, written all or nothing (one place for all).

A command that takes minutes must not find out at the end that ``-o`` cannot be written (an
existing file where a folder is wanted, a path below a file, ``/proc/...``, a read-only
place, a full disk): :func:`check_output_file` and :func:`check_output_folder` try the place
first by writing and removing a small probe file. The results are then written into a
temporary sibling (``.NAME.partial-*``, :func:`partial_folder`) and renamed into place when
complete (:func:`write_file_atomically`, :func:`write_folder_atomically`,
:func:`replace_folder`), so that a failure never leaves a complete-looking mixture of two runs:
the previous results stay as they were, and the message says so. A folder holding other files
(not a previous run's) is refused, never replaced.

:func:`writable_folder` and :func:`writable_file` are for outputs written in place (plots of
the track and contact commands): the folder is created and probed, nothing is renamed.

This module sits at the bottom of the layering (it imports only :mod:`trainsim3d.errors`), so
that every layer writing results uses it.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from trainsim3d.errors import InputError


def _nearest_existing(path: Path) -> Path:
    for parent in path.parents:
        if parent.exists():
            return parent
    return Path(path.anchor or ".")


def _probe(folder: Path) -> None:
    """Write, flush and remove a small file in the existing *folder* (raises OSError)."""
    handle, probe = tempfile.mkstemp(prefix=".trainsim3d-probe-", dir=folder)
    try:
        os.write(handle, b"probe\n")
        os.fsync(handle)
    finally:
        os.close(handle)
        os.unlink(probe)


def _check_place(path: Path, option: str) -> None:
    """The folder that will hold *path* exists or can be made, and can be written."""
    base = _nearest_existing(path)
    if not base.is_dir():
        raise InputError(f"{option} {path}: {base} is a file, so nothing can be created "
                         "inside it")
    try:
        _probe(base)
    except OSError as exc:
        raise InputError(f"{option} {path}: cannot write in {base} "
                         f"({exc.strerror or exc})") from None


def check_output_file(path: str | Path, *, option: str = "-o") -> Path:
    """Check that the file *path* can be written (before any work is done)."""
    path = Path(path).absolute()
    if path.is_dir():
        raise InputError(f"{option} {path}: is a folder; expected the name of a file")
    if path.exists() and not path.is_file():
        raise InputError(f"{option} {path}: exists and is not a regular file")
    _check_place(path, option)
    return path


def check_output_folder(path: str | Path, *, option: str = "-o",
                        marker: str | tuple[str, ...]) -> Path:
    """Check that the results folder *path* can be written (before any work is done).

    An existing folder is replaced only if it is empty or holds a previous run's results
    (it has the file *marker*, or one of the files of a tuple of markers), never a folder of
    other files."""
    path = Path(path).absolute()
    markers = (marker,) if isinstance(marker, str) else tuple(marker)
    if path.exists() and not path.is_dir():
        raise InputError(f"{option} {path}: exists and is a file; expected a results folder")
    if path.is_dir() and any(path.iterdir()) and not any((path / m).is_file() for m in markers):
        raise InputError(f"{option} {path}: the folder holds other files and no "
                         f"{' or '.join(markers)} (not a previous run's results); choose a new "
                         "or empty folder")
    _check_place(path, option)
    return path


def _make_parent(path: Path, option: str) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{option} {path}: cannot create {path.parent} "
                         f"({exc.strerror or exc})") from None


def write_file_atomically(path: str | Path, write: Callable[[Path], None], *,
                          option: str = "-o") -> Path:
    """Call ``write(tmp)`` on a temporary sibling of *path*, then rename it to *path*."""
    path = Path(path).absolute()
    _make_parent(path, option)
    existed = path.exists()
    handle, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.partial-", dir=path.parent)
    os.close(handle)
    tmp = Path(tmp_name)
    try:
        write(tmp)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        kept = "the file still holds the previous run" if existed else "nothing was written"
        raise InputError(f"{option} {path}: writing failed ({exc.strerror or exc}); "
                         f"{kept}") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def partial_folder(path: str | Path, *, option: str = "-o") -> Path:
    """Create and return a temporary sibling folder ``.NAME.partial-*`` of *path* (its parent
    is created if needed), to be put in place by :func:`replace_folder`."""
    path = Path(path).absolute()
    _make_parent(path, option)
    try:
        return Path(tempfile.mkdtemp(prefix=f".{path.name}.partial-", dir=path.parent))
    except OSError as exc:
        raise InputError(f"{option} {path}: cannot write in {path.parent} "
                         f"({exc.strerror or exc})") from None


def replace_folder(tmp: Path, path: str | Path) -> Path:
    """Rename the complete folder *tmp* to *path*; a previous folder at *path* is removed only
    once the new one is in place, and put back if the rename fails (raises OSError then)."""
    path = Path(path).absolute()
    if not path.exists():
        os.rename(tmp, path)
        return path
    old = Path(tempfile.mkdtemp(prefix=f".{path.name}.old-", dir=path.parent))
    os.rename(path, old / path.name)
    try:
        os.rename(tmp, path)
    except OSError:
        os.rename(old / path.name, path)  # the previous run back in its place
        shutil.rmtree(old, ignore_errors=True)
        raise
    shutil.rmtree(old, ignore_errors=True)
    return path


def write_folder_atomically(path: str | Path, write: Callable[[Path], None], *,
                            option: str = "-o") -> Path:
    """Call ``write(tmp)`` on a temporary sibling folder of *path*, then put it in place of
    *path* (a previous folder is removed only once the new one is complete)."""
    path = Path(path).absolute()
    existed = path.exists()
    tmp = partial_folder(path, option=option)
    try:
        write(tmp)
        replace_folder(tmp, path)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        kept = ("the folder still holds the previous run" if existed and path.exists()
                else "nothing was written")
        raise InputError(f"{option} {path}: writing the results failed "
                         f"({exc.strerror or exc}); {kept}") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return path


def writable_folder(path: str | Path, *, option: str = "-o") -> Path:
    """Create folder *path* if needed and check that a file can be written in it (for outputs
    written in place)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"{option} {path}: exists and is a file, not a folder")
    existing = _nearest_existing(path.absolute()) if not path.exists() else path
    if not existing.is_dir():
        raise InputError(f"{option} {path}: {existing} is a file, so it cannot hold a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        _probe(path)
    except OSError as exc:
        raise InputError(f"{option} {path}: cannot write there "
                         f"({exc.strerror or exc})") from None
    return path


def writable_file(path: str | Path, *, option: str = "-o") -> Path:
    """Check that file *path* can be written (its folder is created if needed)."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{option} {path}: is a folder; expected a file name")
    writable_folder(path.parent if str(path.parent) else Path("."), option=option)
    if path.exists() and not os.access(path, os.W_OK):
        raise InputError(f"{option} {path}: the file exists and cannot be overwritten")
    return path
