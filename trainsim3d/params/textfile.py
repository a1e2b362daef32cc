"""Reading data files as text: one place for the file-level checks every reader shares.

Every data file of the project (TOML, CSV, GIS tables, profile files) is UTF-8 text. This
module reads it once and turns what would otherwise be a traceback or silently garbled text into
one :class:`~trainsim3d.errors.InputError` naming the file: a missing file, a folder, a file
that cannot be read, a byte-order mark (named as such: many editors and spreadsheet programs
write one, and it would otherwise show up as a strange first key or column), bytes that are not
UTF-8 (with the line and column where they start, counted as a text editor counts them), and a
NUL byte (a binary file given by mistake).
"""

from __future__ import annotations

import codecs
from pathlib import Path

from trainsim3d.errors import InputError

# longest first: the UTF-32 LE mark begins with the UTF-16 LE one
_BYTE_ORDER_MARKS = (
    (codecs.BOM_UTF32_LE, "UTF-32 LE"), (codecs.BOM_UTF32_BE, "UTF-32 BE"),
    (codecs.BOM_UTF8, "UTF-8"), (codecs.BOM_UTF16_LE, "UTF-16 LE"),
    (codecs.BOM_UTF16_BE, "UTF-16 BE"),
)


def read_bytes(path: str | Path, *, what: str = "file") -> bytes:
    """The bytes of *path*; a missing file, a folder or an unreadable file name the path."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path}: is a folder; expected a {what}")
    if not path.is_file():
        raise InputError(f"{path}: {what} not found")
    try:
        return path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read the {what}: {exc.strerror or exc}") from None


def decode_utf8(data: bytes, path: str | Path) -> str:
    """Decode *data* read from *path* as UTF-8; errors name the file, line and column.

    A byte-order mark is refused by name, with the fix (save as UTF-8 without BOM): the readers
    would otherwise see it as part of the first key or column name.
    """
    for mark, name in _BYTE_ORDER_MARKS:
        if data.startswith(mark):
            raise InputError(f"{path}: starts with a {name} byte-order mark (BOM); save the file "
                             "as UTF-8 without BOM")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        column = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise InputError(f"{path}: line {line}, column {column}: byte 0x{data[exc.start]:02x} is "
                         "not UTF-8 text; save the file as UTF-8") from None
    nul = text.find("\0")
    if nul >= 0:
        line = text.count("\n", 0, nul) + 1
        raise InputError(f"{path}: line {line}: contains a NUL byte; expected a text file, "
                         "not a binary one")
    return text


def read_text(path: str | Path, *, what: str = "file") -> str:
    """The text of a UTF-8 data file, checked as described in the module docstring."""
    return decode_utf8(read_bytes(path, what=what), path)
