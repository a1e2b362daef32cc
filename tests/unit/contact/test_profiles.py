"""Profiles: reading, checks, building from definitions (tests/unit mirrors contact/profiles)."""

import hashlib
from pathlib import Path

import numpy as np
import pytest

from trainsim3d.contact.profiles import (available_profiles, build_profile_from_definition,
                                         load_profile, read_profile_table,
                                         read_simpack_profile, resample_profile)
from trainsim3d.errors import InputError

PROFILE_ROOT = Path(__file__).resolve().parents[3]


def test_registered_names_cover_the_issue():
    names = available_profiles()
    for name in ("S1002", "UIC60", "LM", "CHN60", "AAR1B", "136RE"):
        assert name in names


def test_s1002_read_as_simpack_does():
    # The file's own header: type 1 (wheel), mirror.y = 1, lengths in mm. After mirroring the
    # flange lies at negative y; S1002's flange height is 28 mm above the rolling circle (EN
    # 13715), and the file's largest z is 27.9995 mm.
    wheel = load_profile("S1002")
    assert wheel.kind == "wheel"
    tip = np.argmax(wheel.z_m)
    assert wheel.y_m[tip] < -0.04
    assert wheel.z_m[tip] == pytest.approx(0.028, abs=1e-5)


# SHA-256 of the files as shipped with CONTACT (Manchester benchmark v3 profiles and the wide
# R300 rail of its examples), taken from the upstream files before our note was put on top.
UPSTREAM_SHA256 = {
    "vehicles/profiles/MBench_S1002_v3.prw":
        "008c1aa6293ffc8a5141e78a663b21e39ba8daccd4774029f79cfde0c45e0d1d",
    "track/profiles/MBench_UIC60_v3.prr":
        "5a431b69bd7ae8418b641412da6fdf1d852f4d9865080875cf3f0f3e874e3588",
    "track/profiles/r300_wide.prr":
        "21a256c48c52ecd1cb1a531b56120c6a730135ed0e2afaea1b6a327555c3d13b",
}


@pytest.mark.parametrize("relative", sorted(UPSTREAM_SHA256))
def test_benchmark_profiles_are_the_upstream_files_below_our_note(relative):
    # Each file says it was "copied unchanged below this note": the lines after the note hash to
    # the upstream file's digest, so no point was edited (exact: a hash has no tolerance).
    lines = (PROFILE_ROOT / relative).read_bytes().splitlines(keepends=True)
    note = next(i for i, line in enumerate(lines) if b"opied unchanged below this note" in line)
    body = b"".join(lines[note + 1:])
    assert hashlib.sha256(body).hexdigest() == UPSTREAM_SHA256[relative]


def test_uic60_is_rail_with_crown_at_origin():
    rail = load_profile("UIC60")
    assert rail.kind == "rail"
    # the benchmark file's origin is at the rail top: min z is 0 within 0.1 mm (canted 1:40)
    assert rail.z_m.min() == pytest.approx(0.0, abs=1e-4)


def test_uic60_rebuilt_from_its_radii_matches_the_benchmark_file(tmp_path):
    # 60E1 head radii R300 / R80 / R13 (EN 13674-1) with the transition angles read off the
    # benchmark file's curvature (2.0 deg, 13.3 deg; the same as used for CHN60). Independent
    # reference: the CONTACT file. Tolerance 0.07 mm on the running surface (|y| <= 25 mm):
    # undoing the file's 1:40 cant about the crown leaves a tilt of about 0.002 rad (a linear
    # trend of +-0.05 mm at +-25 mm in the residual), plus 0.01 mm from reading the angles.
    text = """
[meta]
name = "UIC60_rebuilt"
kind = "rail"
source = "EN 13674-1 60E1 radii"
exactness = "test"
[start]
slope = 0.0
""" + "".join(f"""
[[{side}]]
type = "arc"
radius_mm = {r}
end_angle_deg = {sgn * ang}
""" for side, sgn in (("field_side", 1), ("gauge_side", -1))
        for r, ang in ((300.0, 2.0), (80.0, 13.3), (13.0, 80.0)))
    path = tmp_path / "uic60.toml"
    path.write_text(text)
    built = build_profile_from_definition(path)
    ref = load_profile("UIC60")
    theta = np.arctan(1 / 40)  # the benchmark rail is canted 1:40: undo it
    y = np.cos(theta) * ref.y_m - np.sin(theta) * ref.z_m
    z = np.sin(theta) * ref.y_m + np.cos(theta) * ref.z_m
    y -= y[np.argmin(z)]
    z -= z.min()
    order = np.argsort(y)
    y, z = y[order], z[order]
    probe = np.linspace(-0.025, 0.025, 101)
    assert np.max(np.abs(built.z_at(probe) - np.interp(probe, y, z))) < 7e-5


@pytest.mark.parametrize("name,height_mm", [("LM", 27.0), ("AAR1B", 25.4)])
def test_constructed_wheels_have_their_published_flange_height(name, height_mm):
    # flange height is a stated dimension of the definition (TB/T 449: 27 mm; AAR: 1 in);
    # the chain builder must land on it to 0.01 mm
    wheel = load_profile(name)
    assert wheel.kind == "wheel"
    assert wheel.z_m.max() * 1e3 == pytest.approx(height_mm, abs=0.01)


@pytest.mark.parametrize("name,width_mm", [("CHN60", 73.0), ("136RE", 74.61)])
def test_constructed_rails_have_their_head_width(name, width_mm):
    # 136RE: 74.61 mm (2 15/16 in; AREMA section table as printed by Wirth Rail) [read];
    # CHN60: 73 mm (60 kg/m head width on a rail vendor's page, railroad-fastener.com "Detailed
    # explanation of 60kg/m rail parameters" [read]; the standard GB/T 2585 itself not read).
    # 0.3 mm: the constructed heads end 0.5 mm down their sides
    rail = load_profile(name)
    assert (rail.y_m[-1] - rail.y_m[0]) * 1e3 == pytest.approx(width_mm, abs=0.3)


def test_table_roundtrip_and_mirroring(tmp_path):
    wheel = load_profile("S1002")
    path = tmp_path / "worn.csv"
    # written with the flange at +y (as measuring devices often do): must be mirrored back
    rows = "\n".join(f"{-y * 1e3:.6f},{z * 1e3:.6f}" for y, z in zip(wheel.y_m, wheel.z_m))
    path.write_text("# measured wheel\ny_mm,z_mm\n" + rows + "\n")
    read = read_profile_table(path, kind="wheel")
    assert np.allclose(read.y_m, wheel.y_m, atol=1e-9)
    assert np.allclose(read.z_m, wheel.z_m, atol=1e-9)


def test_resample_and_smooth_keep_a_circle():
    # a 300 mm arc resampled at 0.1 mm and smoothed over 1 mm: the Gaussian filter raises z by
    # sigma^2 / (2 R) = 1.7e-6 m; the curvature stays 1/300 within 1 %
    from trainsim3d.contact.profiles import Profile, profile_slope_and_curvature
    y = np.linspace(-0.03, 0.03, 61)
    z = 0.3 - np.sqrt(0.3 ** 2 - y ** 2)
    prof = resample_profile(Profile("arc", "rail", y, z), step_m=1e-4, smoothing_length_m=1e-3)
    _, curv = profile_slope_and_curvature(prof)
    inner = np.abs(prof.y_m) < 0.02
    assert np.allclose(curv[inner], 1 / 0.3, rtol=0.01)
    assert np.max(np.abs(prof.z_m - (0.3 - np.sqrt(0.09 - prof.y_m ** 2)))[inner]) < 3e-6


def test_bad_inputs_name_the_problem(tmp_path):
    nan_file = tmp_path / "nan.csv"
    nan_file.write_text("y_mm,z_mm\n0,0\n1,nan\n2,0.1\n3,0.2\n")
    with pytest.raises(InputError, match=r"nan.csv:3"):
        read_profile_table(nan_file, kind="rail")
    missing = tmp_path / "missing.csv"
    missing.write_text("y_mm,z_mm\n0,0\n1\n2,0.1\n3,0.2\n")
    with pytest.raises(InputError, match=r"missing.csv:3: missing z"):
        read_profile_table(missing, kind="rail")
    back = tmp_path / "back.csv"
    back.write_text("y_mm,z_mm\n0,0\n1,0.1\n0.5,0.2\n3,0.3\n4,0.4\n")
    with pytest.raises(InputError, match=r"back.csv:4: y is not strictly monotonic"):
        read_profile_table(back, kind="rail")
    with pytest.raises(InputError, match=r"did you mean 'S1002'"):
        load_profile("S1003")
    with pytest.raises(InputError, match=r"unknown wheel profile 'UIC60'"):
        load_profile("UIC60", kind="wheel")
    nounit = tmp_path / "nounit.csv"
    nounit.write_text("0,0\n1,0.1\n2,0.2\n3,0.3\n")
    with pytest.raises(InputError, match="length unit"):
        read_profile_table(nounit, kind="rail")


def test_simpack_errors_name_the_line_of_the_file(tmp_path):
    # points out of order after the fourth: the first point that goes back (y = 2.5, on line 11
    # of the file as an editor counts, comments and header included) is named, not its number 5
    ys = [0, 1, 2, 3, 2.5, 4, 3.5, 5, 4.5, 6]
    points = [f"{y} {0.01 * k}" for k, y in enumerate(ys)]
    text = ("% test rail\nheader.begin\n  type = 0\nheader.end\nspline.begin\n"
            "  point.begin\n" + "\n".join(points) + "\n  point.end\nspline.end\n")
    path = tmp_path / "undercut.prr"
    path.write_text(text)
    assert text.splitlines()[11 - 1].startswith("2.5 ")
    with pytest.raises(InputError, match=r"undercut.prr:11: lateral coordinate is not monotonic"):
        read_simpack_profile(path)
    path.write_text(text.replace("type = 0", "type = nan"))
    with pytest.raises(InputError, match=r"header.type = 'nan' is not a finite number"):
        read_simpack_profile(path)


def test_en15302_rail_a_is_60e1_inclined_1_in_20():
    # Independent reference: the Manchester-benchmark UIC60 (60E1) file of CONTACT. Rail A of
    # EN 15302 Annex D, as transcribed (track/profiles/EN15302_RAIL_A.csv), must be that head
    # rotated by the 1:20 inclination (fitted tan = 0.05005) and shifted; residual measured
    # 0.4 um rms, 1.9 um max over y = -28..34 mm. 5 um bounds the transcription's 5-6 digit
    # rounding and the reference file's own cant (1:40 undone about its crown); a 1:40 rail
    # (0.025 rad off) leaves 0.67 mm.
    from scipy.optimize import least_squares
    ref = load_profile("UIC60")
    theta = np.arctan(1 / 40)
    y = np.cos(theta) * ref.y_m - np.sin(theta) * ref.z_m
    z = np.sin(theta) * ref.y_m + np.cos(theta) * ref.z_m
    order = np.argsort(y)
    y, z = y[order], z[order]
    rail = load_profile("EN15302_RAIL_A")
    inner = (rail.y_m > -0.028) & (rail.y_m < 0.034)
    ys, zs = rail.y_m[inner], rail.z_m[inner]

    def residual(p):
        t, dy, dz = p
        return (np.sin(t) * ys + np.cos(t) * zs + dz) - np.interp(np.cos(t) * ys
                                                                   - np.sin(t) * zs + dy, y, z)
    fit = least_squares(residual, [0.0, 0.0, 0.0], x_scale=[0.01, 1e-3, 1e-3])
    assert np.tan(fit.x[0]) == pytest.approx(0.05, abs=2e-4)
    assert np.max(np.abs(fit.fun)) < 5e-6


@pytest.mark.parametrize("letter", ["A", "B", "H", "I"])
def test_en15302_reference_wheels(letter):
    # Annex D wheels: flange height 28 mm above the rolling circle (largest z 27.99999 mm in
    # the table), the table starting at the flange back 70 mm from the rolling circle
    # (WheelsetTrack's default flange-back position), origin on the rolling circle
    wheel = load_profile(f"EN15302_WHEEL_{letter}")
    assert wheel.kind == "wheel"
    assert wheel.z_m.max() == pytest.approx(0.028, abs=1e-6)
    assert wheel.y_m[0] == pytest.approx(-0.070, abs=1e-9)
    assert wheel.z_at(0.0) == pytest.approx(0.0, abs=2e-5)


def test_aar1b_flange_angle_and_taper_are_the_published_ones():
    # S. Cummings (TTCI), "A New Wheel Profile for North American Freight Railroads: AAR-2A",
    # WRI 2018, slide "AAR-1B Profile" [read]: 75 degree flange angle, 1:20 tread taper. The
    # line/arc definition must reproduce both: the steepest flank slope within 0.1 degree (the
    # chain is built from that angle; 0.1 covers the spline slope at the arc/line joint) and
    # the tread slope next to the tape line within 0.001 (1:20 = 0.05)
    from trainsim3d.contact.profiles import profile_slope_and_curvature
    wheel = load_profile("AAR1B")
    slope, _ = profile_slope_and_curvature(wheel)
    flank = np.degrees(np.arctan(np.abs(slope[wheel.y_m < -0.02]).max()))
    assert flank == pytest.approx(75.0, abs=0.1)
    tread = slope[(wheel.y_m > 0.001) & (wheel.y_m < 0.02)]
    assert np.all(np.abs(tread + 0.05) < 1e-3)
