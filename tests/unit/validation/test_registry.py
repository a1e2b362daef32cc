"""The registry of diagnosis causes: the format's names, the ranges, and each cause's change
of the declared model checked against the format's definition of that cause.

The reference is the measured-run format, version 1 ("What a diagnosis names"): its cause and
parameter names, and the meaning of each cause (e.g. ``vehicle_mass``: true wagon masses =
declared x scale; the locomotives keep theirs).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.forces import couplers as cp
from trainsim3d.validation.package import load_measured_run
from trainsim3d.validation.registry import (CAUSES, DIAGNOSABLE, Extension, describe,
                                            parse_extension)
from trainsim3d.validation.replay import build_replay_model
from trainsim3d.validation.synthetic import make_small_package

# the format's table, written out here (not read from the code under test)
FORMAT_CAUSES = {
    "none": (),
    "input_offset": ("offset_km",),
    "coupler_damping": ("damping_scale",),
    "running_resistance": ("resistance_scale",),
    "vehicle_mass": ("mass_scale",),
    "locomotive_fault": ("vehicle", "from_km", "to_km"),
    "brake_delay": ("propagation_speed_mps",),
    "adhesion_limit": ("adhesion_coefficient", "from_km", "to_km"),
}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return load_measured_run(make_small_package(tmp_path_factory.mktemp("reg") / "run", seed=3,
                                                duration_s=40.0))


def test_names_are_the_formats():
    for name, params in FORMAT_CAUSES.items():
        assert name in CAUSES
        assert CAUSES[name].parameter_names == params
    # every cause but none can be diagnosed: it has a fitter
    assert set(DIAGNOSABLE) == set(FORMAT_CAUSES) - {"none"}


@pytest.mark.parametrize("name", sorted(FORMAT_CAUSES))
def test_ranges_and_words(name):
    cause = CAUSES[name]
    values = {}
    for p in cause.parameters:
        assert p.low < p.high
        if p.grid_points:  # the searched range lies inside the allowed one
            assert p.low <= p.fit_low < p.fit_high <= p.high and p.grid_points >= 3
        if p.log:
            assert p.low > 0
        values[p.name] = 1 if p.integer else (
            math.sqrt(p.low * p.high) if p.log else 0.5 * (p.low + p.high))
    if "from_km" in values:
        values["to_km"] = values["from_km"] + 1.0
    text = describe(name, values)
    assert text and "{" not in text


def _model(run, *extensions):
    return build_replay_model(run, extensions)


def test_vehicle_mass_scales_wagons_only(run):
    base, _ = _model(run)
    model, _ = _model(run, Extension("vehicle_mass", {"mass_scale": 1.2}))
    for b, m in zip(base.vehicles, model.vehicles):
        assert m.mass_kg == pytest.approx(b.mass_kg * (1.2 if b.kind == "wagon" else 1.0),
                                          rel=1e-12)


def test_running_resistance_scales_c0_and_cv(run):
    base, _ = _model(run)
    model, _ = _model(run, Extension("running_resistance", {"resistance_scale": 0.7}))
    for b, m in zip(base.vehicles, model.vehicles):
        assert m.resistance_a_n == pytest.approx(0.7 * b.resistance_a_n, rel=1e-12)
        assert m.resistance_b_ns_per_m == pytest.approx(0.7 * b.resistance_b_ns_per_m,
                                                        rel=1e-12)
        assert m.resistance_c_ns2_per_m2 == b.resistance_c_ns2_per_m2  # aerodynamic stays


def test_coupler_damping_and_composition(run):
    base, _ = _model(run)
    # two extensions of one cause compose: 2 x 1.5 = 3 times the declared damping
    model, _ = _model(run, Extension("coupler_damping", {"damping_scale": 2.0}),
                      Extension("coupler_damping", {"damping_scale": 1.5}))
    assert np.allclose(model.connections[:, cp.P_D], 3.0 * base.connections[:, cp.P_D],
                       rtol=1e-12)
    assert np.array_equal(model.connections[:, cp.P_K], base.connections[:, cp.P_K])


def test_input_offset_moves_the_control_points(run):
    _, base = _model(run)
    _, events = _model(run, Extension("input_offset", {"offset_km": 0.25}))
    # logged point = true point + offset: the true point is 250 m before the logged one
    for b, e in zip(base, events):
        assert e.position_m == pytest.approx(b.position_m - 250.0, abs=1e-9)


def test_brake_delay_sets_the_propagation_speed(run):
    model, _ = _model(run, Extension("brake_delay", {"propagation_speed_mps": 90.0}))
    assert model.brakes.service_speed_mps == 90.0
    assert math.isinf(_model(run)[0].brakes.service_speed_mps)  # ECP: at once


def test_zone_causes(run):
    model, _ = _model(run, Extension("locomotive_fault",
                                     {"vehicle": 2, "from_km": 1.0, "to_km": 2.5}))
    assert [(z.vehicle, z.from_m, z.to_m) for z in model.faults] == [(1, 1000.0, 2500.0)]
    model, _ = _model(run, Extension("adhesion_limit",
                                     {"adhesion_coefficient": 0.1, "from_km": 1.0,
                                      "to_km": 2.0}))
    locos = [i for i, v in enumerate(model.vehicles) if v.kind == "locomotive"]
    assert sorted(z.vehicle for z in model.adhesion_zones) == locos
    assert all(z.value == 0.1 and z.from_m == 1000.0 and z.to_m == 2000.0
               for z in model.adhesion_zones)
    with pytest.raises(InputError, match="vehicle 5 is not a locomotive"):
        _model(run, Extension("locomotive_fault", {"vehicle": 5, "from_km": 1.0, "to_km": 2.0}))


@pytest.mark.parametrize("text,expect", [
    ("vehicle_mass:mass_scale=nan", "'mass_scale' must be a finite number, got nan"),
    ("vehicle_mass:mass_scale=inf", "'mass_scale' must be a finite number, got inf"),
    ("vehicle_mass:mass_scale=1e-30", "mass_scale = 1e-30 is outside the cause's range"),
    ("running_resistance:resistance_scale=1e9", "outside the cause's range [0.05, 20]"),
    ("brake_delay:propagation_speed_mps=-3", "'propagation_speed_mps' must be > 0"),
    ("locomotive_fault:vehicle=nan,from_km=1,to_km=2", "'vehicle' must be a finite number"),
    ("locomotive_fault:vehicle=1.5,from_km=1,to_km=2", "'vehicle' must be a whole number"),
    ("locomotive_fault:vehicle=1,from_km=5,to_km=2",
     "the zone is reversed: from_km = 5 km is beyond to_km = 2 km"),
    ("adhesion_limit:adhesion_coefficient=0.1,from_km=9,to_km=3", "the zone is reversed"),
    ("input_offset:offset_km=1e6", "offset_km = 1e+06 km is outside the cause's range"),
    ("input_offset:offset=1", "unknown parameter 'offset' (did you mean 'offset_km'?)"),
    ("vehicle_mas:mass_scale=1", "unknown cause 'vehicle_mas' (did you mean 'vehicle_mass'?)"),
    ("vehicle_mass:mass_scale=1,mass_scale=2", "mass_scale is given twice"),
    ("vehicle_mass:mass_scale", "expected CAUSE:PARAM=VALUE, got 'mass_scale'"),
    ("vehicle_mass:mass_scale=heavy", "value of mass_scale must be a number, got 'heavy'"),
    ("locomotive_fault:vehicle=1,from_km=1", "missing parameter 'to_km'"),
])
def test_with_values_are_checked(text, expect):
    with pytest.raises(InputError) as err:
        parse_extension(text)
    message = str(err.value)
    assert expect in message and message.startswith(f"--with {text!r}")
    assert "\n" not in message


def test_a_new_cause_is_one_entry(tmp_path, monkeypatch):
    """A cause added as one registry entry (here the wagon mass as a percentage over the
    declared one, reusing the mass change) parses, replays as its equivalent format cause
    (+15 % = mass_scale 1.15) and is fitted by the shared one-parameter fitter: on a record
    made with mass_scale 1.15 it finds about +15 %."""
    from trainsim3d.validation import registry
    from trainsim3d.validation.evaluate import Evaluator
    from trainsim3d.validation.replay import replay

    def apply_percent(changes, p, run):
        changes.mass_scale *= 1.0 + p["extra_mass_pct"] / 100.0

    entry = registry.Cause(
        "extra_wagon_mass", (registry.Parameter("extra_mass_pct", "%", -80.0, 400.0, -30.0,
                                                60.0, 7),),
        "the wagons are {extra_mass_pct:+.1f} % heavier than declared", apply_percent,
        fitter=registry.fitters.fit_scalar)
    monkeypatch.setitem(registry.CAUSES, entry.name, entry)
    path = make_small_package(tmp_path / "heavy", seed=11, duration_s=180.0,
                              hidden=[Extension("vehicle_mass", {"mass_scale": 1.12})])
    run = load_measured_run(path)
    ext = parse_extension("extra_wagon_mass:extra_mass_pct=15")
    a = replay(run, [ext], until_s=30.0)
    b = replay(run, [Extension("vehicle_mass", {"mass_scale": 1.15})], until_s=30.0)
    # 1 + 15/100 and 1.15 are the same float: the replays are identical
    assert np.array_equal(a.coupler_a_kn, b.coupler_a_kn)
    assert describe("extra_wagon_mass", ext.parameters) == \
        "the wagons are +15.0 % heavier than declared"
    fit = registry.fit_candidate("extra_wagon_mass", Evaluator(run))
    # the shared fitter's bounded Brent search stops within 1 % of the searched range (0.9
    # points) after at most 8 steps, and the 3-min record's noise (0.15 km/h, 4 kN) adds about
    # as much: measured 10.8 for 12; the tolerance allows 2.2 points
    assert fit.parameters["extra_mass_pct"] == pytest.approx(12.0, abs=2.2)
