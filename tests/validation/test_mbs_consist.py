"""Whole 3-D wagons from the consist builder against conservation laws and published values.

- quasi-static curving: in steady curving the rails' lateral forces on all wheels balance the
  vehicle's unbalanced lateral force, sum(Y) = m (V^2/R cos(phi) - g sin(phi)) (Newton's second
  law along the track's lateral axis; gravity and the centripetal acceleration projected on
  it), at cant deficiency and cant excess on two curves;
- the C70 curving test of Liu, Wang, Zhai et al. (Vehicle System Dynamics 54(11), 2016,
  section 6.3), slow.
The static wheel-load balance is tested through the command line in
tests/integration/test_run3d.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from trainsim3d.mbs import ConsistVehicle, build_consist
from trainsim3d.params.mbs import load_mbs_wagon
from trainsim3d.params.track3d import track3d_from_table
from trainsim3d.params.vehicles import load_vehicle
from trainsim3d.track import load_route
from trainsim3d.units import G_MPS2


def unbalanced_lateral_force_n(route, s_m, *, mass_kg: float, speed_mps):
    """m (a . l - g . l): centripetal acceleration V^2 kappa along the horizontal normal and
    gravity, both projected on the track's lateral axis l (``Alignment.frame``) at s."""
    t, l, _ = (np.atleast_2d(v) for v in route.frame(s_m))
    kappa = np.atleast_1d(route.curvature(s_m))
    horizontal = t.copy()
    horizontal[:, 2] = 0.0
    horizontal /= np.linalg.norm(horizontal, axis=1)[:, None]
    normal = np.cross([0.0, 0.0, 1.0], horizontal)  # horizontal, to the left
    accel = speed_mps ** 2 * kappa * np.einsum("ij,ij->i", normal, l)
    return mass_kg * (accel + G_MPS2 * l[:, 2])


def _run(route_name, speed_kmh, start_m, *, settle_s, duration_s, vehicle="c80"):
    route = load_route(route_name)
    settings = track3d_from_table({"settle_s": settle_s, "output_interval_s": 0.01},
                                  where="test [track3d]")
    v = ConsistVehicle(name=vehicle, wagon=load_mbs_wagon(vehicle),
                       length_m=load_vehicle(vehicle).length_m)
    consist = build_consist([v], route, settings=settings, start_s_m=start_m,
                            speed_mps=speed_kmh / 3.6)
    return route, consist, consist.run(duration_s, output_interval_s=0.01)


# (route, speed): cant 100 mm on rails 1.5 m apart, g sin(phi) = 0.654 m/s^2.
# R 400 m (left curve): 39 km/h -> V^2/R = 0.293, excess 0.36 m/s^2; 72 km/h -> 1.000,
# deficiency 0.35. R 300 m (right curve): 34 km/h -> 0.297, excess 0.36; 62 km/h -> 0.989,
# deficiency 0.34. One excess and one deficiency case on different curves run by default
# (about 30 s each), the other two in the slow suite.
CASES = [
    pytest.param("curve_r400_h100_l80", 39.0, 480.0, id="R400-excess-39kmh"),
    pytest.param("curve_r300", 62.0, 3270.0, id="R300-deficiency-62kmh"),
    pytest.param("curve_r400_h100_l80", 72.0, 480.0, id="R400-deficiency-72kmh",
                 marks=pytest.mark.slow),
    pytest.param("curve_r300", 34.0, 3270.0, id="R300-excess-34kmh", marks=pytest.mark.slow),
]


@pytest.mark.parametrize("route_name,speed_kmh,start_m", CASES)
def test_quasi_static_curving_lateral_balance(route_name, speed_kmh, start_m):
    """One loaded C80 started in the circular part of a canted curve, in steady curving after
    the settle: sum of Y over the 8 wheels against m (V^2/R cos(phi) - g sin(phi))."""
    route, consist, h = _run(route_name, speed_kmh, start_m, settle_s=1.5, duration_s=0.9)
    window = h["time_s"] >= 0.1 - 1e-9
    expected = unbalanced_lateral_force_n(route, h["distance_m"], mass_kg=consist.mass_kg,
                                          speed_mps=h["v1_speed_kmh"] / 3.6)[window]
    assert abs(expected.mean()) > 0.3 * consist.mass_kg  # at least 0.3 m/s^2 unbalanced
    total_y = 1e3 * sum(h[k] for k in h if k.endswith("_Y_kN"))[window]
    # 3 %: the balance is exact for the whole vehicle in steady motion. What the settle leaves
    # is the car body's lower sway (about 0.9 Hz) at a few percent of the balance (measured:
    # +-4 % on R 300 m at 62 km/h); over the 0.8 s window, about one period, its inertia force
    # averages to about 1 %. The speed controller's end forces act along the tangents at the
    # end axles, so their lateral share is below 0.1 % of the expected force.
    assert total_y.mean() == pytest.approx(expected.mean(), rel=0.03)
    # the speed is held (the PI controller): within 0.1 km/h of the start speed
    assert np.all(np.abs(h["v1_speed_kmh"] - speed_kmh) < 0.1)


PUBLISHED = {  # Liu, Wang, Zhai et al. 2016, section 6.3: (tested, simulated)
    "outer": {"Y_kN": (65.0, 59.0), "Q_kN": (127.0, 142.0), "YQ": (0.52, 0.48)},
    "inner": {"Y_kN": (34.0, 32.0), "Q_kN": (133.0, 133.0), "YQ": (0.33, 0.29)},
}


@pytest.mark.slow
def test_c70_curving_r500_against_the_published_band(tmp_path):
    """The leading wheelset of the first C70 in scenarios/c70_curving_r500.toml: maxima of
    the outer and inner wheels' Y, Q and Y/Q, printed against the published band.

    Not expected in the band, and not in it (measured 2026-12-15): with FRA class 5
    irregularities the unfiltered peaks are above it (outer Y 116 kN, Q 156 kN, Y/Q 0.85,
    2 m mean 0.32; inner 47 kN, 140 kN, 0.34); on perfect track the steady curving values are
    below it (outer 23 kN, 129 kN, 0.19; inner 26 kN, 115 kN, 0.23; the leading wheelset in
    flange contact at 9 mm with 1.3 mrad angle of attack). The paper ran measured worn rail
    profiles of that curve and that line's irregularities, which we do not have (new LM on new
    CHN60 at 1:40 here; FRA class 5 is a stand-in), and its filtering of the maxima is not
    stated. What holds whatever the profiles, and is asserted: outer Y and Y/Q above the inner
    ones, both wheel loads within 20 % .. 50 % of the static 115 kN, and the sign of Y (the
    outer rail pushes the wheelset towards the curve's centre).

    With the 3-D couplers this run stopped at t = 4.57 s until the coupler tail friction was
    regularised (eq. 4 evaluated in every Newton iteration chattered between its stick and
    slip forces; tests/unit/mbs/test_coupler.py); measured after that fix (2026-12-21): outer
    Y 112.5 kN, Q 156.8 kN, Y/Q 0.83; inner 46.5 kN, 137.1 kN, 0.34."""
    from trainsim3d.scenario import load_scenario
    from trainsim3d.run3d import run_3d

    sc = load_scenario("scenarios/c70_curving_r500.toml")
    result = run_3d(sc, output_dir=tmp_path / "c70", plots=False)
    wheels = {(w["vehicle"], w["wheelset"], w["side"]): w for w in result.metrics["wheels"]}
    outer, inner = wheels[(1, 1, "right")], wheels[(1, 1, "left")]
    assert outer["outer"] and not inner["outer"]
    report = []
    for name, w in (("outer", outer), ("inner", inner)):
        got = {"Y_kN": abs(w["max_Y_kN"]), "Q_kN": w["max_Q_kN"],
               "YQ": w["max_derailment_coefficient"]}
        for key, (test, sim) in PUBLISHED[name].items():
            report.append(f"{name} {key}: {got[key]:.3f} (test {test}, simulation {sim})")
    print("\n".join(report))
    assert abs(outer["max_Y_kN"]) > abs(inner["max_Y_kN"])
    assert outer["max_derailment_coefficient"] > inner["max_derailment_coefficient"]
    assert outer["max_Y_kN"] > 0.0  # right (outer) wheel of a left curve pushed to the left
    for w in (outer, inner):
        assert 0.8 * 115.0 < w["max_Q_kN"] < 1.5 * 115.0
