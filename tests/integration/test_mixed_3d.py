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


@pytest.fixture(scope="module")
def small_mixed_run(tmp_path_factory):
    """HXD2 + 12 C80 braking into R 300 m, cars 5-7 in 3-D for 1 s after a 1 s settle (20 s
    on the quiet machine), run once for the tests below."""
    from trainsim3d.run_mixed import run_mixed_scenario

    folder = tmp_path_factory.mktemp("small_mixed")
    path = folder / "small.toml"
    path.write_text(SMALL)
    run = run_mixed_scenario(load_scenario(path), output_dir=folder / "out", plots=False)
    return run, folder / "out"


@pytest.mark.slow
def test_small_mixed_run_writes_its_window_and_criteria(small_mixed_run):
    _, out = small_mixed_run
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["window"]["vehicles"] == [5, 6, 7]
    assert "named by the scenario" in metrics["window"]["reason"]
    assert {c["name"] for c in metrics["criteria"]} >= {"EN14363", "GB/T5599-2019"}
    assert all(set(c) >= {"name", "source", "limit", "value", "pass"}
               for c in metrics["criteria"])
    assert np.all(np.isfinite(metrics["coupling"]["position_offset_m"]))


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "known wrong (README State, the mixed model's growing 5 Hz boundary mode): since the "
    "contact's curve slip was fixed, the front boundary coupler 4 reaches +70.5 kN of "
    "tension in one 0.1 s sample, against the 1-D band -123.9..0 kN widened by 30 % (up to "
    "+37 kN); with the old frame-relative slip it passed. Not a steady drag of the window: "
    "its 3-D curving resistance measured on R 500 m is 0.8-1.2 N/kN, the 1-D engine's 600/R "
    "gives 1.2"))
def test_boundary_forces_stay_in_the_1d_band(small_mixed_run):
    """The boundary couplers' forces in the mixed run must stay in the band of the 1-D pass's
    coupler forces over the same span, widened by 30 % of that band: the 3-D window adds
    curving resistance and the lateral components of the coupler bars on R 300 m, which the
    1-D pass does not have (a few kN against a band of about 140 kN here), and the run-in's
    impacts through the slack are phase-sensitive (the README's known limit), so the mixed
    peaks may shift but not leave the 1-D envelope by more than that."""
    run, _ = small_mixed_run
    one_d, c = run.one_d, run.coupling
    span = (one_d.t_s >= 1.0) & (one_d.t_s <= 2.0)
    band = one_d.coupler_force_n[span]
    lo, hi = band.min(), band.max()
    width = hi - lo
    assert width > 5e4  # the braking run-in loads the couplers
    for coupler in (4, 7):  # 1-based boundary couplers of cars 5-7
        f = c["coupler_force_n"][:, coupler - 1]
        assert f.min() >= lo - 0.3 * width and f.max() <= hi + 0.3 * width


@pytest.mark.slow
def test_derailment_c70_r500_runs_past_its_old_stop(tmp_path):
    """The C70 R 500 m derailment scenario, its 3-D span shortened to 4.5 s (the full one is
    10 s): until the centre-plate friction became a per-step stick/slip law the mixed run
    stopped 3.8 s into the coupled span (Newton swinging the leading plate's friction by
    150 kN). It must now run the whole shortened span, with no wheel of the window lifted,
    and give a physical peak Y/Q on the leading wheelset's outer wheel: measured 0.57 at
    8.77 s in the full run (inside this span; its mean over the span is 0.10), so above 0.2
    (a curve that loads the flange side at all) and below 1.2 (the Nadal limit of the LM
    flange: beyond it the wheel would climb). About 1.5 CPU minutes (the full run: 140 CPU s
    for the 1-D pass and 11 s of 3-D)."""
    from trainsim3d.run_mixed import run_mixed_scenario

    scenario = load_scenario(ROOT / "scenarios" / "derailment_c70_r500.toml",
                             overrides={"window.end_s": 10.5})
    run = run_mixed_scenario(scenario, plots=False)
    assert run.metrics["duration_s"] == pytest.approx(4.5)
    times = run.histories["time_s"]
    assert times[-1] == pytest.approx(10.5, abs=0.01)
    lead = next(w for w in run.metrics["wheels"]
                if w["place"] == 5 and w["wheelset"] == 1 and w["outer"])
    assert 0.2 < lead["max_derailment_coefficient"] < 1.2, lead
    assert not any(w["wheel_lifted"] for w in run.metrics["wheels"])
