"""Route files: loading, GIS import, and clear errors on bad data."""

import math
import textwrap

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.track import load_route
from trainsim3d.track.gis import read_gis_features
from trainsim3d.track.routes import equilibrium_cant

GIS_SAMPLE = "gis/sample_offset_track.csv"


def write(tmp_path, body, name="route.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(body))
    return path


META = """
[meta]
source = "test"
"""


def test_r400_route_matches_the_seed_curve():
    route = load_route("curve_r400_h100_l80")
    assert route.curvature(450.0) == pytest.approx(1 / 400, rel=1e-15)
    assert route.cant(450.0) == pytest.approx(0.100, rel=1e-15)
    # tangents of at least 200 m before and after
    assert route.element_length_m[0] >= 200 and route.element_length_m[-1] >= 200
    assert route.element_length_m[1] == 80 and route.element_length_m[3] == 80
    # total deflection: 2 transitions of L/(2R) plus the arc 300/R
    assert route.heading(route.end_m) == pytest.approx(80 / 400 + 300 / 400, rel=1e-14)


def test_route_keys_take_units(tmp_path):
    path = write(tmp_path, META + """
    [route]
    start_m = "1.5 km"
    start_gradient = "-12 permille"
    [[elements]]
    type = "tangent"
    length_m = "0.5 km"
    """)
    route = load_route(path)
    assert (route.start_m, route.end_m) == (1500.0, 2000.0)
    assert route.gradient(1700.0) == pytest.approx(-0.012, rel=1e-15)
    assert route.elevation(2000.0) == pytest.approx(-6.0, rel=1e-12)


CURVE = """
[[elements]]
type = "tangent"
length_m = 100
[[elements]]
type = "clothoid"
length_m = 60
{clothoid_extra}
[[elements]]
type = "circular"
length_m = 100
radius_m = {radius}
cant_m = {cant}
[[elements]]
type = "clothoid"
length_m = 60
[[elements]]
type = "tangent"
length_m = 100
"""


def curve(**kw):
    values = dict(radius=400, cant=0.1, clothoid_extra="")
    values.update(kw)
    return META + CURVE.format(**values)


def test_cant_beyond_the_stated_limit_names_the_element(tmp_path):
    path = write(tmp_path, curve(cant='"190 mm"'))
    with pytest.raises(InputError, match=r"element 3 \(circular at 160.000 m\): cant_m 0.1900 m "
                                         r"exceeds the limit max_cant_m = 0.1800 m"):
        load_route(path)
    path = write(tmp_path, "[route]\nmax_cant_m = \"80 mm\"\n" + curve())
    with pytest.raises(InputError, match="element 3 .*exceeds the limit max_cant_m = 0.0800"):
        load_route(path)


def test_transition_shorter_than_its_runoff(tmp_path):
    path = write(tmp_path, curve(clothoid_extra="runoff_length_m = 75"))
    with pytest.raises(InputError, match=r"element 2 \(clothoid at 100.000 m\): transition length "
                                         r"60.000 m is shorter than its run-off"):
        load_route(path)


def test_negative_radius_where_not_allowed(tmp_path):
    path = write(tmp_path, curve() + """
    [[vertical]]
    s_m = 200
    gradient = "5 permille"
    radius_m = -3000
    """)
    with pytest.raises(InputError, match="vertical point 1 at 200.000 m: vertical curve radius "
                                         "-3000.0 m is not allowed"):
        load_route(path)
    path = write(tmp_path, curve(cant=-0.05))
    with pytest.raises(InputError, match=r"element 3 .*cant_m -0.05 m is negative"):
        load_route(path)


def test_radius_on_a_tangent_is_rejected_with_the_valid_keys(tmp_path):
    path = write(tmp_path, META + """
    [[elements]]
    type = "tangent"
    length_m = 100
    radius_m = 300
    """)
    with pytest.raises(InputError, match=r"\[\[elements\]\] 1 \(tangent\): unknown key 'radius_m'"):
        load_route(path)


def test_overlapping_and_gapped_elements(tmp_path):
    body = curve().replace("type = \"circular\"\n", "type = \"circular\"\nstart_m = 150\n")
    with pytest.raises(InputError, match=r"element 3 \(circular at 160.000 m\): start_m 150.000 m "
                                         r"overlaps the previous element.*by 10.000 m"):
        load_route(write(tmp_path, body))
    body = curve().replace("type = \"circular\"\n", "type = \"circular\"\nstart_m = 170\n")
    with pytest.raises(InputError, match="element 3 .*leaves a gap of 10.000 m"):
        load_route(write(tmp_path, body))


def test_overlapping_vertical_curves(tmp_path):
    body = curve() + """
    [[vertical]]
    s_m = 150
    gradient = "10 permille"
    radius_m = 10000
    [[vertical]]
    s_m = 200
    gradient = "0 permille"
    radius_m = 10000
    """
    # tangent lengths 50 m each: the curves span 100..200 and 150..250 m
    with pytest.raises(InputError, match="vertical point 2.*overlaps the one of point 1 ending at "
                                         "200.000 m"):
        load_route(write(tmp_path, body))


def test_cant_without_a_transition(tmp_path):
    path = write(tmp_path, META + """
    [[elements]]
    type = "tangent"
    length_m = 100
    [[elements]]
    type = "circular"
    length_m = 100
    radius_m = 500
    cant_m = 0.05
    [[elements]]
    type = "clothoid"
    length_m = 50
    """)
    with pytest.raises(InputError, match="element 2 .*cant changes abruptly.*clothoid transition"):
        load_route(path)


@pytest.mark.parametrize("bad, message", [
    ('type = "spiral"', "'spiral' is not valid.*valid: tangent, clothoid, circular"),
    ('type = "circular"\nradius_m = 20', r"\|radius_m\| 20.0 m is below the minimum 50.0 m"),
    ('type = "clothoid"\nrunoff = "cosin"', "did you mean 'cosine'"),
    ('type = "tangent"\nlenght_m = 3', "did you mean 'length_m'"),
])
def test_bad_element_keys(tmp_path, bad, message):
    body = META + "[[elements]]\nlength_m = 100\n" + bad + "\n"
    with pytest.raises(InputError, match=message):
        load_route(write(tmp_path, body))


def test_missing_meta_and_unknown_name(tmp_path):
    with pytest.raises(InputError, match=r"missing section \[meta\]"):
        load_route(write(tmp_path, '[[elements]]\ntype = "tangent"\nlength_m = 5\n'))
    with pytest.raises(InputError, match="did you mean 'curve_r300'"):
        load_route("curve_r30")


def test_runoff_shape_by_name(tmp_path):
    route = load_route(write(tmp_path, curve(clothoid_extra='runoff = "cosine"')))
    # half-cosine at mid transition: half the cant; at a quarter (1 - cos(pi/4))/2 of it
    assert route.cant(130.0) == pytest.approx(0.05, abs=1e-15)
    assert route.cant(115.0) == pytest.approx(0.1 * (1 - math.cos(math.pi / 4)) / 2, rel=1e-12)
    # the exit clothoid keeps the route default (linear)
    assert route.cant(290.0) == pytest.approx(0.05, abs=1e-15)
    assert route.cant(275.0) == pytest.approx(0.075, rel=1e-12)


def test_gis_import_keeps_the_gis_curves_and_grades():
    route = load_route("gis_sample_offset")
    gis = read_gis_features(route.source)
    # mid-curve points: curvature equals the GIS 1/R; mid-tangent: zero
    mids = 0.5 * (gis.curve_start_m + gis.curve_end_m)
    assert np.allclose(route.curvature(mids), 1.0 / gis.curve_radius_m, rtol=1e-14)
    gaps = 0.5 * (gis.curve_end_m[:-1] + gis.curve_start_m[1:])
    assert np.allclose(route.curvature(gaps), 0.0, atol=0)
    # equilibrium cant at 60 km/h rounded to 5 mm and capped at 150 mm: R 500 -> 85 mm
    r500 = mids[np.argmin(np.abs(gis.curve_radius_m - 500))]
    expected = round(float(equilibrium_cant(500, speed_mps=60 / 3.6, rail_spacing_m=1.5)) / 0.005) * 0.005
    assert route.cant(r500) == pytest.approx(expected, abs=1e-15)
    # away from vertical curves the gradient is the GIS grade 1/h (read_gis_features' grade_at)
    s = np.linspace(0, route.end_m, 4701)
    far = np.min(np.abs(s[:, None] - gis.slope_start_m[None, :]), axis=1) > 100
    assert np.allclose(route.gradient(s[far]), gis.grade_at(s[far]), atol=1e-15)
    # the vertical curves preserve the elevation of the GIS grade lines beyond them
    # (exact integral of the piecewise-constant GIS grade; symmetric vertical curves leave the
    # grade lines unchanged, so only round-off remains)
    edges = np.append(gis.slope_start_m, route.end_m)
    z_gis = sum(g * np.clip(s - a, 0, b - a) for g, a, b in zip(gis.grade, edges[:-1], edges[1:]))
    assert np.allclose(route.elevation(s[far]), z_gis[far], atol=1e-9)


def test_csv_loads_directly():
    from trainsim3d.params.datapath import shipped_data_dir
    route = load_route(shipped_data_dir() / "track" / GIS_SAMPLE)
    assert route.end_m == 47000.0
    assert route.curvature(600.0) == pytest.approx(-1e-3, rel=1e-14)
