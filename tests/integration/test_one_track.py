"""One track per scenario: the 1-D grade and curvature profile is the Alignment's, along every
shipped route (a GIS route included: read once, its clothoids and vertical curves in both),
and a measured run's replay takes its profile from the Alignment of its track.csv."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from trainsim3d.longitudinal.profile import profile_from_alignment, route_profile
from trainsim3d.scenario import load_scenario
from trainsim3d.track import load_route, route_names
from trainsim3d.validation.package import load_measured_run
from trainsim3d.validation.replay import build_replay_model

ROOT = Path(__file__).resolve().parents[2]


def _exact(route, s):
    """sin(theta) and |curvature| of the Alignment itself."""
    g = np.asarray(route.gradient(s))
    return g / np.sqrt(1 + g * g), np.abs(np.asarray(route.curvature(s)))


@pytest.mark.parametrize("name", route_names())
def test_profile_follows_the_alignment(name):
    route = load_route(name)
    profile = profile_from_alignment(route, spacing_m=1.0)
    nodes = profile.s_m
    assert nodes[0] == route.start_m and nodes[-1] == route.end_m
    assert np.max(np.diff(nodes)) <= 1.0 + 1e-9
    sin_nodes, curv_nodes = _exact(route, nodes)
    # at its nodes the profile holds the Alignment's values (the same evaluation)
    assert np.array_equal(profile.sin_grade, sin_nodes)
    assert np.array_equal(profile.abs_curvature_per_m, curv_nodes)
    # between nodes: the Alignment's gradient g is piecewise linear in s (parabolic pieces of
    # rate r) and its curvature piecewise linear (clothoids). In an interval without a joint
    # the curvature is interpolated exactly (to rounding) and sin(atan g) to the interpolation
    # error h^2/8 max|f''| with f'' = -3 g r^2 to first order: 3 |g| r^2 h^2 / 8 (4.5e-11 on
    # the -12 permille descent). In an interval with a joint (closed interval: a jump at a
    # node spoils both sides) the interpolant lies between the two node values, so it is off
    # by at most the spread of the exact values over the interval
    mids = 0.5 * (nodes[1:] + nodes[:-1])
    sin_mid, curv_mid = _exact(route, mids)
    err_g = np.abs(profile.sin_grade_at(mids) - sin_mid)
    err_c = np.abs(profile.curvature_at(mids) - curv_mid)
    joints = np.unique(np.concatenate([route.element_start_m, route.profile_start_m]))
    has_joint = np.zeros(mids.size, dtype=bool)
    lo = np.searchsorted(nodes, joints, side="left") - 1   # interval ending at or after joint
    hi = np.searchsorted(nodes, joints, side="right") - 1  # interval starting at or before it
    for a, b in zip(lo, hi):
        has_joint[max(a, 0):min(b, mids.size - 1) + 1] = True
    h = float(np.max(np.diff(nodes)))
    bound_g = 3.0 * np.max(np.abs(sin_nodes)) * np.max(np.abs(route.profile_rate_1pm)) ** 2 \
        * h * h / 8.0 * 1.01 + 1e-15
    assert np.all(err_g[~has_joint] <= bound_g), err_g[~has_joint].max()
    assert np.all(err_c[~has_joint] <= 1e-12 * max(1.0, curv_nodes.max()))
    for j in np.flatnonzero(has_joint):
        fine = np.linspace(nodes[j], nodes[j + 1], 201)
        g, c = _exact(route, fine)
        assert err_g[j] <= np.ptp(g) + 1e-15, (name, nodes[j])
        assert err_c[j] <= np.ptp(c) + 1e-15, (name, nodes[j])
    # and the same holds inside the margin the scenarios add (end values held)
    padded = profile_from_alignment(route, spacing_m=1.0, margin_m=500.0)
    assert padded.sin_grade_at(route.start_m - 400.0) == profile.sin_grade[0]
    assert padded.curvature_at(route.end_m + 400.0) == profile.abs_curvature_per_m[-1]


def test_gis_scenario_uses_the_alignment_of_its_route():
    sc = load_scenario(ROOT / "scenarios" / "coalink_gis_ecp.toml")
    assert "gis" in Path(sc.route_path).read_text()
    expected = profile_from_alignment(sc.route, spacing_m=1.0, margin_m=sc.model.length_m
                                      + 10000.0)
    assert np.array_equal(sc.model.profile.s_m, expected.s_m)
    assert np.array_equal(sc.model.profile.sin_grade, expected.sin_grade)
    assert np.array_equal(sc.model.profile.abs_curvature_per_m, expected.abs_curvature_per_m)
    # the GIS table's step curvature is not what the 1-D pass sees: at a curve's GIS start
    # the Alignment is in the middle of its entry clothoid (half the circular curvature)
    s_mid = float(sc.route.element_start_m[1] + 0.5 * (sc.route.element_start_m[2]
                                                        - sc.route.element_start_m[1]))
    k_full = abs(float(sc.route.curvature(sc.route.element_start_m[2] + 1.0)))
    assert sc.model.profile.curvature_at(s_mid) == pytest.approx(0.5 * k_full, rel=0.02)


def test_replay_uses_the_alignment_of_its_track_csv():
    run = load_measured_run(ROOT / "tests" / "data" / "measured-runs" / "sample-offset")
    model, _ = build_replay_model(run)
    # the run's track.csv becomes one Alignment, the one a scenario naming that table as its
    # route gets, and the replay's profile is that Alignment's
    route = load_route(run.path / "track.csv")
    expected = route_profile(route, train_length_m=model.length_m)
    assert np.array_equal(model.profile.s_m, expected.s_m)
    assert np.array_equal(model.profile.sin_grade, expected.sin_grade)
    assert np.array_equal(model.profile.abs_curvature_per_m, expected.abs_curvature_per_m)
    # not the table's steps: at the GIS start of the first curve the Alignment is in the
    # middle of its entry clothoid (half the circular curvature)
    start = float(run.track.curve_start_m[0])
    k_full = abs(1.0 / float(run.track.curve_radius_m[0]))
    assert model.profile.curvature_at(start) == pytest.approx(0.5 * k_full, rel=0.02)
    assert abs(float(run.track.curvature_at(start))) == k_full
