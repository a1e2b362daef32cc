"""Equivalent conicity against the EN 15302 Annex E benchmark cases, within Annex F's tolerance.

References (all [read], none recalled):

* EN 15302:2008+A1:2010, Annex D (reference profiles: wheels A, B, H, I; rail A), Annex E
  (results: the rolling-radius difference functions and the equivalent conicity of nine cases,
  E1-E4 symmetric, E5-E8 with wheel diameters 920/918 mm, E9 wheel A right and B left), Annex F
  (tolerance on tan(gamma_e): +- min(0.05; 0.5 tan(gamma_e))). The standard itself is not
  public; its tables are used as transcribed in two MIT-licensed public repositories by E.
  Tamburini (criogenox): B_ECC-Equivalent-Conicity-Calculation (commit 6e33d432; files
  data/dr_ce_E1..E9.dat = dr(y), data/ben_E1..E9.dat = conicity with tolerance limits; README
  table of cases: gauge 1435.16 mm, diameters 920/920 and 920/918 mm) and
  A_WRCC-Wheel-Rail-Contact-Characterization (commit c668f80b; data/RUIC519A/B/H/I.dat and
  SUIC519A.dat = the Annex D profiles resampled to 1001 points). Copies with their provenance:
  tests/unit/contact/data/en15302_annex_e_*.csv, vehicles/profiles/EN15302_*.csv,
  track/profiles/EN15302_RAIL_A.csv.
* The Annex F formula is quoted in that README; the limit columns of the conicity files equal it
  to the rounding of 0.001 wherever tan(gamma_e) >= 0.02 (checked below), so the band tested
  here is the one of the standard, not one chosen for this code.

Two levels, as the standard's benchmark:

1. dr(y) of Annex E -> conicity (the calculation method, ``en15302_conicity``): all nine cases,
   every tabulated amplitude whose turning points lie in the table (amplitudes 1.0-7.1 mm).
2. Annex D profiles -> dr(y) (our contact geometry) -> conicity: all nine cases, E5-E8 with
   the left wheel turned to 918 mm (``WheelsetTrack(radius_left_m=0.459)``; dr(0) = +1.000 mm
   in Annex E, so the 918 mm wheel is the left one in its dr = r_right - r_left) and E9 with
   wheel A right and B left (``wheel_left``). Set-up read from the sources above: diameter
   920 mm, rail A as given (already
   inclined 1:20, see test_profiles), gauge 1435.16 mm 14 mm below the rail top, flange backs
   1360 mm apart (wheel reference point 70 mm from the flange back: both profiles' reference
   points then sit 750 mm from the track centre). Annex E's dr functions are reproduced without
   wheelset roll (each wheel lowered onto its own rail; max |dr error| for |y| <= 5.5 mm:
   E1 0.096, E2 0.045, E4 0.071 mm; with roll 0.35, 0.18, 0.25 mm), so that is what is tested.
   The asymmetric cases measured the same way: E5 0.040, E6 0.045, E8 0.071, E9 0.099 mm
   (E9: dr(0) = -0.187 against -0.182 mm); E7 and E3 (wheel H) differ by up to 2.3 mm only at
   the contact jump, whose position differs by < 0.1 mm (see SENSITIVE below).

References
----------
EN_15302
"""

import dataclasses
import csv
from pathlib import Path

import numpy as np
import pytest

from trainsim3d.contact.geometry import (ContactGeometry, WheelsetTrack, contact_table,
                                         en15302_conicity, equivalent_conicity,
                                         klingel_conicity)
from trainsim3d.contact.profiles import load_profile

DATA = Path(__file__).resolve().parents[1] / "unit" / "contact" / "data"
CASES = [f"E{i}" for i in range(1, 10)]


def _read(name):
    lines = [line for line in (DATA / name).read_text().splitlines() if not line.startswith("#")]
    rows = list(csv.reader(lines))
    out = {}
    for row in rows[1:]:
        out.setdefault(row[0], []).append([float(v) for v in row[1:]])
    return {case: np.array(values) for case, values in out.items()}


DELTA_R = _read("en15302_annex_e_delta_r.csv")   # case -> [y_mm, dr_mm]
CONICITY = _read("en15302_annex_e_conicity.csv")  # case -> [amp, gamma, upper, lower, up2, lo2]


def test_tolerance_columns_are_annex_f():
    # the limits in the transcribed files are gamma +- min(0.05, 0.5 gamma) to their rounding
    # (0.001, so 0.0015 with the rounding of gamma itself); at gamma = 0 (E4, a cylindrical
    # zone) the file gives an upper limit of 0.010
    allrows = np.vstack(list(CONICITY.values()))
    gamma, upper, lower = allrows[:, 1], allrows[:, 2], allrows[:, 3]
    band = np.minimum(0.05, 0.5 * gamma)
    big = gamma >= 0.02
    assert big.sum() > 500
    assert np.max(np.abs(upper[big] - (gamma[big] + band[big]))) <= 0.0015
    assert np.max(np.abs(lower[big] - (gamma[big] - band[big]))) <= 0.0015


@pytest.mark.parametrize("case", CASES)
def test_conicity_from_annex_e_delta_r(case):
    y_mm, dr_mm = DELTA_R[case].T
    table = CONICITY[case]
    checked = 0
    worst = 0.0
    for amp, gamma, upper, lower, _, _ in table:
        try:
            value = float(en15302_conicity(y_mm * 1e-3, dr_mm * 1e-3, amp * 1e-3))
        except ValueError as err:  # turning points beyond the tabulated dr
            assert "beyond the table" in str(err)
            continue
        checked += 1
        # EN 15302 acceptance: inside the Annex F band of the reference result
        assert lower - 1e-9 <= value <= upper + 1e-9, (case, amp, value, gamma)
        worst = max(worst, abs(value - gamma))
    # every case keeps most of its 66 amplitudes (the asymmetric ones lose the largest, whose
    # far turning point leaves the table)
    assert checked >= 40
    # and much closer than the band: 0.0005 is the rounding of the reference values; the rest
    # (measured up to 0.0062, E5 at 1.5 mm) is the reference method smoothing the contact jumps
    # of the 0.1 mm dr table (a cubic spline of S(y) in that program) where we take dr
    # piecewise linear. 0.008 keeps that margin and fails any change of method or definition of
    # the amplitude (half peak-to-peak about the shifted equilibrium of E5-E9) by far.
    assert worst <= 0.008, (case, worst)


@pytest.mark.parametrize("case", ["E1", "E2", "E3"])
def test_klingel_time_integration_agrees_on_symmetric_cases(case):
    # klingel_conicity integrates the same kinematic equation in distance (solve_ivp) instead of
    # the quadrature: a second, independent route to the same reference values. Symmetric
    # cases only (it starts from y = amplitude); E4 has no restoring force below 1.8 mm.
    y_mm, dr_mm = DELTA_R[case].T
    for amp, gamma, upper, lower, _, _ in CONICITY[case]:
        if amp not in (1.0, 2.0, 3.0, 4.0, 5.0, 6.0):
            continue
        value = klingel_conicity(y_mm * 1e-3, dr_mm * 1e-3, amp * 1e-3, nominal_radius_m=0.46,
                                 half_contact_distance_m=0.75)
        assert lower <= value <= upper, (case, amp, value, gamma)


def test_harmonic_linearisation_is_within_the_band_on_a_smooth_case():
    # the harmonic (describing-function) conicity is not EN 15302's definition; on the smooth
    # dr of E1 it stays inside the Annex F band up to 6 mm (measured error <= 0.004). It is NOT
    # acceptable near contact jumps: E2 at 3.0 mm gives 0.090 against 0.058 (band 0.029-0.086)
    y_mm, dr_mm = DELTA_R["E1"].T
    for amp, gamma, upper, lower, _, _ in CONICITY["E1"]:
        if amp > 6.0:
            continue
        value = float(equivalent_conicity(y_mm * 1e-3, dr_mm * 1e-3, amp * 1e-3))
        assert lower <= value <= upper, (amp, value, gamma)
    y2, dr2 = DELTA_R["E2"].T
    assert float(equivalent_conicity(y2 * 1e-3, dr2 * 1e-3, 3e-3)) > CONICITY["E2"][20, 2]


ANNEX_E_SETUP = WheelsetTrack(nominal_radius_m=0.46, back_to_back_m=1.360, gauge_m=1.43516,
                              gauge_height_m=0.014, rail_inclination_rad=0.0)


@pytest.fixture(scope="module")
def profile_delta_r():
    rail = load_profile("EN15302_RAIL_A")
    y = np.round(np.arange(-7.2, 7.2001, 0.1), 2) * 1e-3
    out = {}
    for case, (right, left, radius_left) in PROFILE_CASES.items():
        setup = dataclasses.replace(ANNEX_E_SETUP, radius_left_m=radius_left)
        geometry = ContactGeometry(load_profile(f"EN15302_WHEEL_{right}"), rail, setup,
                                   wheelset_roll=False,
                                   wheel_left=load_profile(f"EN15302_WHEEL_{left}"))
        out[case] = contact_table(geometry, y)
    return y, out


# case: right wheel, left wheel, left radius (m); right radius 0.46 m (920 mm) throughout
PROFILE_CASES = {"E1": ("A", "A", 0.46), "E2": ("B", "B", 0.46), "E3": ("H", "H", 0.46),
                 "E4": ("I", "I", 0.46), "E5": ("A", "A", 0.459), "E6": ("B", "B", 0.459),
                 "E7": ("H", "H", 0.459), "E8": ("I", "I", 0.459), "E9": ("A", "B", 0.46)}


# E3 (wheel H) jumps from tread to flange-root contact at y = 2.48 mm here and between 2.5 and
# 2.6 mm in Annex E: a 4 micrometre difference of the rigid gap between the two candidate points
# (the gap closes by 0.175 mm per mm of shift), below the resolution of the resampled profile
# tables. An oscillation of 2.5-3.0 mm amplitude just reaches the jump in one and not in the
# other, which changes the conicity there by more than the fixed band; these two amplitudes are
# held to the wider band of the same reference file (upper2/lower2), which widens exactly where
# the conicity is this sensitive to the amplitude.
SENSITIVE = {("E3", 2.5), ("E3", 3.0)}
# E7 (wheel H, left wheel 918 mm): the equilibrium moves off centre and the far turning point
# reaches the same jump at amplitudes 4.0-5.0 mm; there the conicity is inside the fixed band
# but measured at 0.77 (4.0 mm) and 0.73 (5.0 mm) of its half-width: held to 0.85 of it.
NEAR_JUMP = {("E7", 4.0), ("E7", 4.5), ("E7", 5.0)}


@pytest.mark.parametrize("case", CASES)
def test_reference_profiles_give_annex_e_conicity(profile_delta_r, case):
    y, tables = profile_delta_r
    dr = tables[case].rolling_radius_difference_m
    assert np.all(tables[case].roll_rad == 0.0)
    checked = 0
    for amp, gamma, upper, lower, upper2, lower2 in CONICITY[case]:
        if amp not in np.arange(1.0, 6.51, 0.5):
            continue
        try:
            value = float(en15302_conicity(y, dr, amp * 1e-3))
        except ValueError as err:  # E5-E8 at 6.5 mm: the far turning point leaves the table
            assert "beyond the table" in str(err) and case in ("E5", "E6", "E7", "E8")
            continue
        checked += 1
        if (case, amp) in SENSITIVE:
            assert lower2 <= value <= upper2, (case, amp, value, gamma)
        else:
            assert lower <= value <= upper, (case, amp, value, gamma)
            # measured: at most 0.11 of the band's half-width for E1, E2 and E4, 0.31 for E3
            # (at 3.5 mm, next to its jump), 0.09-0.17 for E5, E6, E8, E9 (different diameters
            # or profiles), E7 see NEAR_JUMP; 0.4 (+0.002 for the rounding) keeps a margin and
            # still fails a rail or a wheel misplaced by 0.1 mm (measured 1.8-2.0 of the band)
            # or the wheelset roll switched on (3.3)
            share = 0.85 if (case, amp) in NEAR_JUMP else 0.4
            assert abs(value - gamma) <= share * (upper - gamma) + 0.002, (case, amp, value)
    assert checked >= 11


@pytest.mark.parametrize("case", ["E5", "E6", "E7", "E8", "E9"])
def test_asymmetric_wheelsets_offset_dr_as_annex_e(profile_delta_r, case):
    # dr(0): 920/918 mm gives r_right - r_left = +1.000 mm exactly (E5-E8, Annex E: 1.000);
    # E9 (A right, B left, no radius offset) -0.182 mm in Annex E from the profiles' shapes,
    # reproduced within the 0.01 mm that bounds the profile-level dr error near the centre
    # (measured 0.005 mm)
    y, tables = profile_delta_r
    dr = tables[case].rolling_radius_difference_m
    y_mm, dr_mm = DELTA_R[case].T
    expect = float(np.interp(0.0, y_mm, dr_mm)) * 1e-3
    tol = 1e-12 if case != "E9" else 1e-5
    assert float(np.interp(0.0, y, dr)) == pytest.approx(expect, abs=tol)
    if case != "E9":
        # each wheel lowered onto its own rail: the 1 mm radius offset moves no contact, so
        # dr is the symmetric case's plus 1 mm at every shift (E5 = E1 + 1 mm, ...)
        symmetric = tables[f"E{int(case[1]) - 4}"].rolling_radius_difference_m
        assert np.max(np.abs(dr - symmetric - 1e-3)) < 1e-12
