"""Batch files and checks shared by the batch tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trainsim3d.batch import store

ROOT = Path(__file__).resolve().parents[3]
SCENARIO = ROOT / "scenarios" / "short_braking_7.toml"


def write_batch(path: Path, *, vary: str, fixed: str = '"scenario.duration_s" = 4.0',
                extra: str = "") -> Path:
    """A batch file over the short braking scenario."""
    path.write_text(f"""[meta]
name = "test batch"
[batch]
scenario = "{SCENARIO}"
[fixed]
{fixed}
[vary]
{vary}
{extra}
""")
    return path


TWENTY = ('"scenario.start_speed_kmh" = {start = 40.0, stop = 80.0, step = 10.0}\n'
          '"driving.2.brake_pipe_reduction_kpa" = [50.0, 80.0, 110.0, 140.0]')


FAILING = ('"scenario.start_speed_kmh" = [60.0]\n'
           '"vehicles.hxd2.vehicle.mass_kg" = [500.0, 126000.0, -1.0]')
FAILING_ZIP = ('[zip]\n"scenario.dt_s" = [0.05, 1e-5]\n'
               '"scenario.duration_s" = [4.0, 400.0]')


def write_failing_batch(path: Path) -> Path:
    """Six runs: a 500 kg locomotive at dt 0.05 s diverges, -1 kg is refused by the vehicle
    loader, 400 s simulated at dt 1e-5 s (40 million steps of 7 vehicles: several seconds even on
    an idle machine; 20 s finished inside the limit there) exceeds a 1 s limit,
    and 4 s of the 126 t locomotive at dt 0.05 s is fine."""
    return write_batch(path, vary=FAILING, fixed="", extra=FAILING_ZIP)


def run_arrays(outdir: Path) -> dict:
    """run_id -> (scalars, time-history columns) of every run folder."""
    out = {}
    for folder in sorted(store.runs_dir(outdir).iterdir()):
        scalars = store.read_json(folder / "metrics.json")["scalars"]
        out[folder.name] = (scalars, store.read_timeseries(folder))
    return out


def assert_bit_identical(a: dict, b: dict) -> None:
    assert sorted(a) == sorted(b)
    for run_id, (scalars, series) in a.items():
        other_scalars, other_series = b[run_id]
        assert scalars == other_scalars, run_id
        assert sorted(series) == sorted(other_series)
        for name, values in series.items():
            # bit for bit: the same float64 values, not merely close ones
            assert np.array_equal(values, other_series[name]), (run_id, name)
            assert values.tobytes() == other_series[name].tobytes(), (run_id, name)
