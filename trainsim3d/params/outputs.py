"""Checking output paths before the work: one place for ``-o`` of every command.

A command that finds only after a long simulation that its output folder cannot be written
loses the work. :func:`writable_folder` and :func:`writable_file` are called once the inputs are
read and before the computation: they create the folder (and its parents) and write and remove a
small probe file, so that an existing file in the way, a file's child, a read-only or virtual
file system (``/proc``) and a full disk are each reported at once, in one line naming the option
and the path.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from trainsim3d.errors import InputError


def _nearest_existing(path: Path) -> Path:
    probe = path
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    return probe


def writable_folder(path: str | Path, *, option: str = "-o") -> Path:
    """Create folder *path* if needed and check that a file can be written in it."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"{option} {path}: exists and is a file, not a folder")
    existing = _nearest_existing(path)
    if existing.exists() and not existing.is_dir():
        raise InputError(f"{option} {path}: {existing} is a file, so it cannot hold a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        handle, probe = tempfile.mkstemp(prefix=".trainsim3d-probe-", dir=path)
        try:
            os.write(handle, b"probe\n")
            os.fsync(handle)
        finally:
            os.close(handle)
            os.unlink(probe)
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise InputError(f"{option} {path}: cannot write there ({reason})") from None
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
