"""Citations: every work is in trainsim3d.references once, docstrings cite it by key, and no
file of the repository points at a folder outside it."""

from __future__ import annotations

import ast
import re
import subprocess
from pathlib import Path

import pytest

from trainsim3d.errors import InputError
from trainsim3d.references import REFERENCES, cite

ROOT = Path(__file__).resolve().parents[2]
KEY = re.compile(r"^[A-Z][A-Z0-9]*(_[A-Z0-9]+)*$")
# Paths that name the steering folder outside the repository, and its files. Written in pieces
# so that this file does not match itself.
OUTSIDE = re.compile("|".join([
    r"\bseeds" + "/",
    r"\bshared" + "/",
    r"TRAINSIM3D" + "_SHARED",
    r"(?<![\w/])" + "REFERENCES" + r"\.md",
    r"(?<![\w/])" + "DESIGN" + r"\.md",
    r"EXUDYN" + r"-NOTES",
]))
SKIP_DIRS = {".git", ".venv", "build", "dist", "__pycache__", ".pytest_cache", "out"}
TEXT_SUFFIXES = {".py", ".toml", ".md", ".txt", ".csv", ".json", ".cfg", ".in", ".prw", ".prr",
                 ".sh", ""}


def _repo_files() -> list[Path]:
    """The repository's files: git's list when this is a git checkout, else a walk."""
    try:
        listed = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True,
                                check=True, timeout=60).stdout
        files = [ROOT / p for p in listed.decode().split("\0") if p]
    except (OSError, subprocess.SubprocessError):
        files = [p for p in ROOT.rglob("*") if p.is_file()
                 and not SKIP_DIRS & set(p.relative_to(ROOT).parts)
                 and not any(part.endswith(".egg-info") for part in p.parts)]
    return [p for p in files if p.is_file() and p.suffix.lower() in TEXT_SUFFIXES]


def test_keys_are_short_upper_case_names_with_a_title():
    for key, ref in REFERENCES.items():
        assert KEY.match(key) and ref.key == key
        assert ref.title and cite(key).startswith((ref.authors[0] if ref.authors else '"'))


def test_a_paper_is_cited_as_its_text_gives_it():
    # the fields stated by the paper itself (journal page header): nothing more, nothing less
    assert cite("TRAIN_TRACK_2016") .startswith(
        '"Establishment and verification of three-dimensional dynamic model for heavy-haul '
        'train-track coupled system", Vehicle System Dynamics 54(11), pp. 1511-1537, 2016.')


def test_unknown_key_lists_the_closest():
    with pytest.raises(InputError, match=r"unknown reference 'CHOU_XIA_2006' \(did you mean "
                                         r"'CHOU_XIA_2007'\?\)"):
        cite("CHOU_XIA_2006")


def test_no_file_names_a_folder_outside_the_repository():
    found = []
    for path in _repo_files():
        text = path.read_text(encoding="utf-8", errors="replace")
        for number, line in enumerate(text.splitlines(), start=1):
            if OUTSIDE.search(line):
                found.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()[:80]}")
    assert not found, "\n".join(found)


def _docstrings(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            doc = ast.get_docstring(node, clean=True)
            if doc:
                yield node, doc


def _reference_lines(doc: str) -> list[str]:
    """The lines of a numpy-style "References" section (until a blank line before the next
    section heading, or the end)."""
    lines = doc.splitlines()
    out = []
    for i in range(len(lines) - 1):
        if lines[i].strip() == "References" and set(lines[i + 1].strip()) == {"-"}:
            for line in lines[i + 2:]:
                if not line.strip():
                    break
                if not line[0].isspace():  # an indented line continues the entry above
                    out.append(line.strip())
    return out


def test_every_key_in_a_references_section_exists():
    cited, bad = 0, []
    for path in sorted(ROOT.glob("**/*.py")):
        if SKIP_DIRS & set(path.relative_to(ROOT).parts):
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node, doc in _docstrings(tree):
            for line in _reference_lines(doc):
                key = re.split(r"[\s,;:.]", line, maxsplit=1)[0]
                if key not in REFERENCES:
                    where = getattr(node, "name", "module")
                    bad.append(f"{path.relative_to(ROOT)} {where}: '{line}'")
                cited += 1
    assert not bad, "not a key of trainsim3d.references:\n" + "\n".join(bad)
    assert cited > 0  # the check looked at real sections
