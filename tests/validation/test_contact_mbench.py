"""Manchester benchmark case A-2.2 against CONTACT (tests/data/contact/).

S1002 on UIC60 (1:40 in the file), Fz 10 kN per wheel, mu 0.3, G 82 GPa, nu 0.28, gauge 1435 mm,
back-to-back 1360 mm, radius 460 mm, y = 0-10 mm, yaw 2.4 y mrad, V = 2 m/s. Our simplification:
rigid contact search on the contact locus of the yawed wheelset (straight rail), one Hertz ellipse
per contact point (multi-Hertzian), FASTSIM, pitch rate 2V/(r_left + r_right) from our own
geometry. CONTACT solves the exact non-Hertzian problem on the actual profiles.

Measured differences (N; mu Fz = 3000 N):
* tread contact, single patch (y = 1-4 mm and 5.5-6 mm): FX within 110 N, FY within 240 N
  (worst: the right wheel at 1 mm, where the S1002 contact is still wide and non-elliptic);
* flange contact (y >= 6.5 mm, right wheel): FY within 2.2 % (272 N of 12 480 N), FX within
  165 N; the left (tread) wheel within 115 N;
* near-conformal two-point region (y = 0-0.5 mm) and the tread-to-root jump (4.5-5 mm): up to
  460 N in FX and 870 N in FY: there CONTACT's single wide non-elliptic patch is replaced by
  two Hertz ellipses, the simplification this test bounds more loosely.
With the former 2-D search (contact points at zero yaw, ``yaw_in_contact_search=False``) the
flange FY was within 233 N and FX within 245 N, the left wheel within 90 N: taking the yaw
(up to 24 mrad here) into the search moves the flange contact 12-17 mm ahead of the axle and
changes these forces by up to 500 N, within the tolerances below either way.

References
----------
MANCHESTER_CONTACT_BENCHMARK
VOLLEBREGT_CONTACT
"""

import csv
from pathlib import Path

import numpy as np
import pytest

from trainsim3d.contact.geometry import ContactGeometry
from trainsim3d.contact.wheelset import wheelset_rail_forces

DATA = Path(__file__).resolve().parents[1] / "data" / "contact"
MU_FZ = 0.3 * 1e4


def _reference(side):
    with (DATA / f"contact_mbench_a22_{side}.csv").open() as handle:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(handle)]


@pytest.fixture(scope="module")
def results():
    geometry = ContactGeometry("S1002", "UIC60")
    rows = []
    for left, right in zip(_reference("left"), _reference("right")):
        y = left["y_mm"] * 1e-3
        fl, fr, _ = wheelset_rail_forces(geometry, y_m=y, yaw_rad=left["yaw_rad"],
                                         wheel_load_n=1e4, speed_mps=2.0, friction=0.3,
                                         law="fastsim", n_x=30, n_y=30)
        rows.append((left["y_mm"], fl, fr, left, right))
    return rows


def test_vertical_load_is_carried(results):
    # the approach is solved so that FZ on each rail is the prescribed 10 kN (bisection 1e-13 m)
    for _, fl, fr, _, _ in results:
        assert fl.fz_n == pytest.approx(1e4, rel=1e-6) and fr.fz_n == pytest.approx(1e4, rel=1e-6)


def test_flange_contact_jump(results):
    # CONTACT: FY of the right rail jumps from 1.4 kN to 12.5 kN between 6.0 and 6.5 mm; ours
    # must jump at the same step, with a flange angle above 60 deg after it
    by_y = {y: fr for y, _, fr, _, _ in results}
    assert by_y[6.0].fy_n < 2000 < 10000 < by_y[6.5].fy_n
    assert np.degrees(max(by_y[6.5].contact_angles_rad)) > 60
    assert np.degrees(max(by_y[6.0].contact_angles_rad)) < 30


def test_tread_forces(results):
    # single-patch tread contact: the Hertz ellipse and FASTSIM against CONTACT's exact solution;
    # tolerance 0.1 mu Fz = 300 N, which covers FASTSIM's 5 % accuracy and the ellipse error
    # of the wide S1002 tread patch (measured max 245 N)
    for y, fl, fr, left, right in results:
        if 1.0 <= y <= 4.0 or 5.5 <= y <= 6.0:
            assert abs(fl.fx_n - left["FX_TR"]) < 0.1 * MU_FZ, y
            assert abs(fl.fy_n - left["FY_TR"]) < 0.1 * MU_FZ, y
            assert abs(fr.fx_n - right["FX_TR"]) < 0.1 * MU_FZ, y
            assert abs(fr.fy_n - right["FY_TR"]) < 0.1 * MU_FZ, y


def test_flange_forces(results):
    # flange contact: FY of the flanging wheel within 4 % (the normal force component
    # dominates: N sin(delta) with delta 46-68 deg; measured 2 %); FX within 0.1 mu Fz
    for y, fl, fr, left, right in results:
        if y >= 6.5:
            assert fr.fy_n == pytest.approx(right["FY_TR"], rel=0.04), y
            assert abs(fr.fx_n - right["FX_TR"]) < 0.1 * MU_FZ, y
            assert abs(fl.fx_n - left["FX_TR"]) < 0.1 * MU_FZ, y
            assert abs(fl.fy_n - left["FY_TR"]) < 0.1 * MU_FZ, y


def test_two_point_regions_loosely(results):
    # near-conformal contact (0-0.5 mm) and the tread-to-root jump (4.5-5 mm): two Hertz
    # ellipses instead of one non-elliptic patch; bounded by 0.3 mu Fz (measured 0.29 mu Fz)
    for y, fl, fr, left, right in results:
        if y <= 0.5 or 4.5 <= y <= 5.0:
            for mine, ref in ((fl, left), (fr, right)):
                assert abs(mine.fx_n - ref["FX_TR"]) < 0.3 * MU_FZ, y
                assert abs(mine.fy_n - ref["FY_TR"]) < 0.3 * MU_FZ, y
