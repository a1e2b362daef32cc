"""Code version of a run: the package version and, in a git checkout, the commit and a digest
of uncommitted changes to the package, so that a run id changes whenever the code does.

One place for every writer of results (runs, 3-D runs, batches) to say which code made them.
"""

from __future__ import annotations

import hashlib
import subprocess
from functools import lru_cache
from pathlib import Path

from trainsim3d import __version__

PACKAGE_DIR = Path(__file__).resolve().parent


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", *args], capture_output=True, cwd=PACKAGE_DIR, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.decode("utf-8", "replace") if out.returncode == 0 else None


@lru_cache(maxsize=1)
def code_version() -> str:
    """``"0.1.0"``, or ``"0.1.0+g<commit>"`` in a clean git checkout, or
    ``"0.1.0+g<commit>.dirty<digest of git diff HEAD -- trainsim3d>"``.

    Untracked files are not part of the digest (add them to git to make them count).
    """
    commit = _git("rev-parse", "HEAD")
    if not commit:
        return __version__
    version = f"{__version__}+g{commit.strip()[:12]}"
    diff = _git("diff", "HEAD", "--", str(PACKAGE_DIR))
    if diff:
        version += ".dirty" + hashlib.sha256(diff.encode()).hexdigest()[:10]
    return version


@lru_cache(maxsize=1)
def git_revision() -> str:
    """The short commit of the checkout the package runs from, or ``"unknown"``."""
    out = _git("rev-parse", "--short", "HEAD")
    return out.strip() if out and out.strip() else "unknown"
