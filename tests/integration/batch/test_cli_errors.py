"""Bad input to the batch and report commands: one line naming what was wrong, exit status 2."""

from __future__ import annotations

import pytest

from trainsim3d.cli import main

from .helpers import ROOT

SMOKE = str(ROOT / "scenarios" / "batch_smoke.toml")


@pytest.mark.parametrize("args, message", [
    ([SMOKE, "--backend", "fast"], "unknown backend 'fast' (did you mean 'dask'?)"),
    ([SMOKE, "--workers", "0"], "--workers: expected an integer >= 1"),
    ([SMOKE, "--timeout-s", "-1"], "--timeout-s: expected a positive number"),
    ([SMOKE, "--scheduler", "tcp://127.0.0.1:1"], "--scheduler goes with --backend dask"),
    (["nosuch_batch.toml"], "nosuch_batch.toml: batch file not found"),
])
def test_batch_command_bad_input(tmp_path, capsys, args, message):
    assert main(["batch", *args, "-o", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_report_of_a_folder_that_is_no_batch(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a batch output folder (no batch.json)" in err[0]
