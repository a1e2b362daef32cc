"""The shared readers and checks: text files, CSV tables, schema ranges, output paths."""

from __future__ import annotations

import codecs
import math

import pytest

from trainsim3d.errors import InputError
from trainsim3d.params.csvfile import cell_float, cell_int, read_csv_table
from trainsim3d.outputs import writable_file, writable_folder
from trainsim3d.params.schema import Field, check_interval, check_sections, check_table
from trainsim3d.params.textfile import read_text


# text files

def test_utf8_text_is_read(tmp_path):
    path = tmp_path / "a.toml"
    path.write_bytes("name = \"Grünau ‰\"\n".encode())
    assert read_text(path) == "name = \"Grünau ‰\"\n"


@pytest.mark.parametrize("mark, name", [(codecs.BOM_UTF8, "UTF-8"),
                                        (codecs.BOM_UTF16_LE, "UTF-16 LE"),
                                        (codecs.BOM_UTF16_BE, "UTF-16 BE"),
                                        (codecs.BOM_UTF32_LE, "UTF-32 LE")])
def test_byte_order_mark_is_named(tmp_path, mark, name):
    path = tmp_path / "a.csv"
    path.write_bytes(mark + b"km,magnitude,type\n")
    with pytest.raises(InputError, match=f"a.csv: starts with a {name} byte-order mark"):
        read_text(path)


def test_non_utf8_byte_is_located_as_an_editor_counts(tmp_path):
    path = tmp_path / "a.csv"
    # line 3, column 5 (1-based): the Latin-1 byte of 'ü'
    path.write_bytes(b"km,magnitude,type\n0,0,1\n0,Gr\xfcnau,8\n")
    with pytest.raises(InputError, match=r"a.csv: line 3, column 5: byte 0xfc is not UTF-8"):
        read_text(path)


def test_nul_byte_folder_and_missing_file(tmp_path):
    path = tmp_path / "a.prr"
    path.write_bytes(b"header.begin\n\0\0")
    with pytest.raises(InputError, match="a.prr: line 2: contains a NUL byte"):
        read_text(path)
    with pytest.raises(InputError, match="is a folder"):
        read_text(tmp_path)
    with pytest.raises(InputError, match="nothing.toml: file not found"):
        read_text(tmp_path / "nothing.toml")


# CSV tables

def test_rows_carry_editor_line_numbers(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text('km,name\n\n1.0,"two\nlines"\n\n2.0,b\n')
    table = read_csv_table(path)
    assert table.header == ["km", "name"]
    assert [r[0] for r in table.rows] == ["1.0", "2.0"]
    # header line 1, blank line 2, the quoted row starts on line 3 and ends on 4, blank 5
    assert table.lines == [3, 6]
    assert table.where(1, "km").endswith("t.csv: row 6, column km")


def test_over_long_fields_are_refused(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("km,name\n1," + "x" * 20_000 + "\n")
    with pytest.raises(InputError, match="t.csv: row 2: a field is longer than 10000"):
        read_csv_table(path)
    path.write_text('km,name\n1,"' + "x" * 200_000 + '"\n')  # beyond the csv module's limit
    with pytest.raises(InputError, match="t.csv: row 2: a field is longer than 10000"):
        read_csv_table(path)


def test_empty_csv_names_the_expected_header(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("\n\n")
    with pytest.raises(InputError, match="empty file; expected header km,magnitude,type"):
        read_csv_table(path, expected="km,magnitude,type")


@pytest.mark.parametrize("text", ["nan", "inf", "-inf", "x", "", "2.5", "1e400"])
def test_cell_int_refuses_what_is_not_a_whole_number(text):
    with pytest.raises(InputError, match="here: expected a whole number"):
        cell_int(text, where="here")


def test_cells_read_good_numbers():
    assert cell_int("3", where="w") == 3 and cell_int("3.0", where="w") == 3
    assert cell_float(" -1.5e3 ", where="w") == -1500.0
    with pytest.raises(InputError, match="not finite"):
        cell_float("nan", where="w")


# schema: ranges in the key's unit

SPEED = Field("start_speed_kmh", min=0.0, max=400.0, dimension="speed", unit="km/h")


def test_range_is_compared_in_the_keys_unit():
    # 450 km/h is 125 m/s: a limit of 400 compared in SI would let it through
    with pytest.raises(InputError, match=r"start_speed_kmh: 450.0 km/h is out of range; "
                                         r"expected \[0, 400\] km/h"):
        check_table({"start_speed_kmh": 450}, [SPEED], where="s.toml [scenario]")
    got = check_table({"start_speed_kmh": 399}, [SPEED], where="w")["start_speed_kmh"]
    assert got == pytest.approx(399 / 3.6, rel=1e-15)  # returned in SI


def test_value_in_another_unit_is_shown_in_the_keys_unit():
    with pytest.raises(InputError, match=r"468.0 km/h \(written '130 m/s'\) is out of range"):
        check_table({"start_speed_kmh": "130 m/s"}, [SPEED], where="w")


def test_integers_beyond_floats_and_lists_increasing():
    count = Field("count", "int", min=1, max=1000)
    with pytest.raises(InputError,
                       match=r"count: 100000000000\.\.\. \(401 digits\) is out of range"):
        check_table({"count": 10 ** 400}, [count], where="w")
    with pytest.raises(InputError, match="far too large"):
        check_table({"x": 10 ** 400}, [Field("x")], where="w")
    speeds = Field("table_speed_kmh", "list", min=0.0, max=400.0, increasing=True,
                   unit="km/h")
    with pytest.raises(InputError, match=r"table_speed_kmh: values must increase strictly; "
                                         r"item 3 \(30.0 km/h\) follows 40.0 km/h"):
        check_table({"table_speed_kmh": [0, 40, 30]}, [speeds], where="w")
    assert check_table({"table_speed_kmh": [0, 40]}, [speeds], where="w")["table_speed_kmh"] \
        == [0.0, 40.0]
    with pytest.raises(InputError, match="must be a finite number"):
        check_table({"table_speed_kmh": [0, math.nan]}, [speeds], where="w")


def test_sections_shape():
    shape = dict(tables=("meta", "coupler"), arrays=("consist",), required=("meta",))
    with pytest.raises(InputError, match="'coupler' must be a table"):
        check_sections({"meta": {}, "coupler": "linear_slack"}, where="v.toml", **shape)
    with pytest.raises(InputError, match=r"written \[\[consist\]\] \(double brackets\)"):
        check_sections({"meta": {}, "consist": {"vehicle": "c80"}}, where="v.toml", **shape)
    with pytest.raises(InputError, match=r"unknown section \[cuopler\] \(did you mean "
                                         r"'coupler'\?\)"):
        check_sections({"meta": {}, "cuopler": {}}, where="v.toml", **shape)
    with pytest.raises(InputError, match=r"missing section \[meta\]"):
        check_sections({}, where="v.toml", **shape)
    check_sections({"meta": {}, "consist": [{}]}, where="v.toml", **shape)


def test_reversed_interval():
    with pytest.raises(InputError, match="reversed interval, to_km = 1.5 km is before "
                                         "from_km = 2 km"):
        check_interval({"from_km": 2.0, "to_km": 1.5}, "from_km", "to_km", where="w", unit="km")
    check_interval({"from_km": 2.0, "to_km": None}, "from_km", "to_km", where="w")


# output paths

def test_output_folder_checks(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(InputError, match="-o .*file: exists and is a file, not a folder"):
        writable_folder(blocker)
    with pytest.raises(InputError, match="is a file, so it cannot hold a folder"):
        writable_folder(blocker / "sub" / "deeper")
    with pytest.raises(InputError, match="cannot write there"):
        writable_folder("/proc/trainsim3d-test")
    made = writable_folder(tmp_path / "new" / "out")
    assert made.is_dir() and list(made.iterdir()) == []  # the probe file is gone
    with pytest.raises(InputError, match="is a folder; expected a file name"):
        writable_file(made)
    assert writable_file(tmp_path / "x" / "out.csv").parent.is_dir()
