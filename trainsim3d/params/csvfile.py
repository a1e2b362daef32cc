"""Reading CSV data files: one place for the file-level and cell-level checks.

:func:`read_csv_table` reads the text through :mod:`trainsim3d.params.textfile` (UTF-8, no
byte-order mark), turns the csv module's own errors (a field longer than its limit, a stray
quote) into one-line errors, drops blank lines and keeps, for every data row, its line number as
a text editor counts it (the header is line 1), so that every later message can name the row a
user finds in the file. :func:`cell_float` and :func:`cell_int` read one cell: a whole number
is checked to be one (``2.5`` is not read as 2; NaN and inf are refused, never turned into an
overflow).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

from trainsim3d.errors import InputError
from trainsim3d.params.textfile import read_text

MAX_FIELD_CHARS = 10_000
"""Longest cell accepted; the numbers and names of our tables are far shorter."""


@dataclass(frozen=True)
class CsvTable:
    """Header (stripped), data rows and each row's line number in the file (header: 1)."""

    path: Path
    header: list[str]
    rows: list[list[str]]
    lines: list[int]

    def column(self, name: str) -> int:
        """Index of column *name*."""
        return self.header.index(name)

    def cell(self, r: int, name: str) -> str:
        """Stripped text of column *name* in data row *r* (``""`` where the row is short)."""
        j = self.header.index(name)
        row = self.rows[r]
        return row[j].strip() if j < len(row) else ""

    def where(self, r: int, name: str | None = None) -> str:
        """``"file: row N, column c"`` of data row *r*, N as a text editor counts lines."""
        column = f", column {name}" if name else ""
        return f"{self.path}: row {self.lines[r]}{column}"


def read_csv_table(path: str | Path, *, expected: str = "") -> CsvTable:
    """Read a CSV file; errors name the file (and line). *expected* describes the header."""
    path = Path(path)
    text = read_text(path)
    reader = csv.reader(io.StringIO(text, newline=""))
    hint = f"; expected header {expected}" if expected else ""
    rows: list[list[str]] = []
    lines: list[int] = []
    header: list[str] | None = None
    try:
        for row in reader:
            if not row or all(not cell.strip() for cell in row):
                continue
            if any(len(cell) > MAX_FIELD_CHARS for cell in row):
                raise InputError(f"{path}: row {reader.line_num}: a field is longer than "
                                 f"{MAX_FIELD_CHARS} characters; expected numbers or short "
                                 "names (a missing quote or line break?)")
            if header is None:
                header = [h.strip() for h in row]
                continue
            rows.append(row)
            # line_num is the last line of the row; a row spanning lines starts earlier
            lines.append(reader.line_num - sum(cell.count("\n") for cell in row))
    except csv.Error as exc:
        if "field larger than field limit" in str(exc):
            raise InputError(f"{path}: row {reader.line_num}: a field is longer than "
                             f"{MAX_FIELD_CHARS} characters; expected numbers or short names "
                             "(a missing quote or line break?)") from None
        raise InputError(f"{path}: row {reader.line_num}: not readable as CSV ({exc})") from None
    if header is None:
        raise InputError(f"{path}: empty file{hint}")
    return CsvTable(path=path, header=header, rows=rows, lines=lines)


def read_csv_rows(path: str | Path, *, expected: str = "") -> tuple[list[str], list[list[str]]]:
    """Header and rows of a CSV file, checked as :func:`read_csv_table` says.

    Unlike :func:`read_csv_table`, the rows keep the csv module's empty row for each blank
    line after the header, so that ``enumerate(rows, start=2)`` counts lines as an editor does
    (except inside quoted fields that span lines); callers skip the empty rows.
    """
    table = read_csv_table(path, expected=expected)
    rows: list[list[str]] = []
    line = 1
    for row, row_line in zip(table.rows, table.lines):
        rows.extend([] for _ in range(row_line - line - 1))
        rows.append(row)
        line = row_line + sum(cell.count("\n") for cell in row)
    return table.header, rows


def cell_float(text: str, *, where: str, what: str = "a number") -> float:
    """A finite number from a CSV cell; errors say *where* and what came."""
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{where}: expected {what}, got {text!r}") from None
    if not math.isfinite(value):
        raise InputError(f"{where}: expected {what}, got {text!r} (not finite)")
    return value


def cell_int(text: str, *, where: str, what: str = "a whole number") -> int:
    """A whole number from a CSV cell (``3`` or ``3.0``, not ``2.5``, NaN or inf)."""
    value = cell_float(text, where=where, what=what)
    if value != round(value) or abs(value) > 2 ** 53:
        raise InputError(f"{where}: expected {what}, got {text!r}")
    return int(value)
