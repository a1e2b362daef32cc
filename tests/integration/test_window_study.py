"""The window-size study reduced to N = 1 and N = 3 (studies/window_size.py, a short span)."""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _study():
    spec = importlib.util.spec_from_file_location("window_size", ROOT / "studies" /
                                                  "window_size.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_single_wagon_window_holds_the_couplers_on_its_centre_line(tmp_path):
    """The curving-under-braking train (140 kPa) with the 30th car alone in 3-D (N = 1) and
    with its two neighbours (N = 3), 0.3 s after a 1 s settle on R 300 m (about 1 min on a
    loaded machine).

    With N = 3 the focus car's couplers are 3-D bars between cars on the curve: their steady
    swing angle relative to the car is the geometric one, the chord angle between the car's
    centre line and the track tangent half a vehicle pitch away, ``L / (2 R)`` = 12 m / 600 m
    = 1.146 deg (C80, 12.0 m over couplers); the tolerance, 25 %, holds the cars' lateral play
    in the track and the bogies' offsets from the chord (a few mm over the 1.6 m bar is 0.1-0.2
    deg). Their lateral force on the car is then of the order of ``F sin(theta)`` (F the
    coupler's compression); a factor of 3 around it holds the tail friction's moment, which
    adds a lateral pair of the same order (mu F r over the bar). With N = 1 the couplers are
    the 1-D chain's, prescribed along the car's centre line: no swing, no lateral force, while
    their axial force is still the braking train's compression (tens of kN, from the 1-D side):
    the constraint the window-size study of the 2016 heavy-haul model finds at N = 1."""
    study = _study()
    out = tmp_path / "study"
    assert study.main(["--sizes", "1,3", "--span-s", "0.3", "--out", str(out)]) == 0
    record = json.loads((out / "window_size.json").read_text())
    assert record["failed"] == []
    runs = {r["N"]: r for r in record["runs"]}
    one, three = runs[1], runs[3]
    assert one["window"] == [31] and three["window"] == [30, 31, 32]
    geometric_deg = math.degrees(12.0 / (2.0 * 300.0))
    for end in ("front", "rear"):
        assert one[f"{end}_prescribed"] and not three[f"{end}_prescribed"]
        assert one[f"{end}_swing_deg"] == 0.0 and one[f"{end}_coupler_lateral_kN"] == 0.0
        assert one[f"{end}_coupler_max_abs_kN"] > 30.0
        assert three[f"{end}_swing_mean_deg"] == pytest.approx(geometric_deg, rel=0.25)
        f_sin = three[f"{end}_coupler_max_abs_kN"] * math.sin(math.radians(
            three[f"{end}_swing_deg"]))
        assert f_sin / 3.0 <= three[f"{end}_coupler_lateral_kN"] <= 3.0 * f_sin
    # the differences are written against the largest window
    diff = {d["N"]: d for d in record["difference_pct_vs_largest"]}
    assert diff[3]["max_outer_Y_kN"] == 0.0
    assert (out / "window_size.csv").read_text().splitlines()[0].startswith("N,")


def test_a_window_of_ten_is_refused_naming_the_limit():
    """The mixed run takes at most MAX_WINDOW_VEHICLES (9) 3-D vehicles: the window-size
    study's N = 7 fits, ten are refused before anything is built (one 1-D pass, a few s)."""
    from trainsim3d.errors import InputError
    from trainsim3d.run_mixed import MAX_WINDOW_VEHICLES, run_mixed_scenario
    from trainsim3d.scenario import load_scenario

    assert MAX_WINDOW_VEHICLES >= 7
    sc = load_scenario(ROOT / "scenarios" / "curving_under_braking_r300.toml",
                       overrides={"window.vehicles": list(range(26, 36)),
                                  "scenario.duration_s": 8.0, "window.end_s": 6.0})
    with pytest.raises(InputError, match=r"\[window\]: 10 vehicles in 3-D; a mixed run's "
                                         r"window takes at most 9"):
        run_mixed_scenario(sc, plots=False)


def test_curving_study_refuses_an_unknown_part(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("curving_braking", ROOT / "studies" /
                                                  "curving_braking.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    with pytest.raises(SystemExit) as stop:
        module.main(["--parts", "train,sweeps", "--out", str(tmp_path / "out")])
    assert stop.value.code == 2
    assert "--parts 'train,sweeps': expected a comma-separated choice of train, braking, " \
           "sweep" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()  # nothing written, no run started
