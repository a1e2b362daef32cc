"""The mixed run with a 3-D window (Exudyn): boundary coupler forces against the 1-D pass."""

from __future__ import annotations

from pathlib import Path

import json

import numpy as np
import pytest

from trainsim3d.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
SMALL = f"""
[meta]
name = "small mixed"
[scenario]
route = "{ROOT}/track/curve_r300.toml"
start_km = 3.2
start_speed_kmh = 60.0
duration_s = 4.0
output_interval_s = 0.1
[brakes]
system = "pneumatic"
[[consist]]
vehicle = "hxd2"
[[consist]]
vehicle = "c80"
count = 12
[[driving]]
at_s = 0.0
notch = 0
air_brake = "release"
[[driving]]
at_s = 0.5
brake_pipe_reduction_kpa = 140.0
[window]
vehicles = [5, 6, 7]
start_s = 1.0
end_s = 2.0
[track3d]
track_model = "rigid"
output_interval_s = 0.01
settle_s = 1.0
"""


@pytest.mark.slow
def test_boundary_forces_stay_in_the_1d_band(tmp_path):
    """HXD2 + 12 C80 braking into R 300 m, cars 5-7 in 3-D for 1 s after a 1 s settle (about
    2.5 min on a loaded machine). The boundary couplers' forces in the mixed run must stay in
    the band of the 1-D pass's coupler forces over the same span, widened by 30 % of that band:
    the 3-D window adds curving resistance and the lateral components of the coupler bars on
    R 300 m, which the 1-D pass does not have (a few kN against a band of about 140 kN here),
    and the run-in's impacts through the slack are phase-sensitive (the README's known limit),
    so the mixed peaks may shift but not leave the 1-D envelope by more than that."""
    from trainsim3d.run_mixed import run_mixed_scenario

    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    run = run_mixed_scenario(load_scenario(path), output_dir=tmp_path / "out", plots=False)
    one_d, c = run.one_d, run.coupling
    span = (one_d.t_s >= 1.0) & (one_d.t_s <= 2.0)
    band = one_d.coupler_force_n[span]
    lo, hi = band.min(), band.max()
    width = hi - lo
    assert width > 5e4  # the braking run-in loads the couplers
    for coupler in (4, 7):  # 1-based boundary couplers of cars 5-7
        f = c["coupler_force_n"][:, coupler - 1]
        assert f.min() >= lo - 0.3 * width and f.max() <= hi + 0.3 * width
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["window"]["vehicles"] == [5, 6, 7]
    assert "named by the scenario" in metrics["window"]["reason"]
    assert {c["name"] for c in metrics["criteria"]} >= {"EN14363", "GB/T5599-2019"}
    assert all(set(c) >= {"name", "source", "limit", "value", "pass"}
               for c in metrics["criteria"])
    assert np.all(np.isfinite(metrics["coupling"]["position_offset_m"]))
