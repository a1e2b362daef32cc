"""Equivalent conicity: harmonic linearisation against an independent Klingel integration.

EN 15302 defines the equivalent conicity from the wavelength of the kinematic motion
(Klingel, gamma_e = (2 pi / lambda)^2 e0 r0) and computes it from the rolling-radius difference
function. Its Annex E benchmark cases are tested in test_contact_en15302.py; the independent
reference here, for the profiles of this project, is (a) closed forms for cones (tests/unit/contact/test_geometry.py)
and (b) the nonlinear Klingel motion integrated in time for the real S1002/UIC60 and LM/CHN60
Delta-r functions of our geometry. Tolerance 0.005: far inside EN 15302 Annex F's
+-min(0.05, 0.5 gamma_e) (read, see test_contact_en15302.py), about twice what the two methods
differ by here (0.0015 at 3 mm and 0.0027 at 2 mm for S1002/UIC60).

References
----------
EN_15302
"""

import numpy as np
import pytest

from trainsim3d.contact.geometry import (ContactGeometry, WheelsetTrack, contact_table,
                                         equivalent_conicity, klingel_conicity)


@pytest.fixture(scope="module")
def s1002_uic60():
    geometry = ContactGeometry("S1002", "UIC60")
    y = np.linspace(-0.008, 0.008, 161)
    return y, contact_table(geometry, y).rolling_radius_difference_m


@pytest.mark.parametrize("amplitude_mm", [2.0, 3.0, 4.0])
def test_s1002_uic60_methods_agree(s1002_uic60, amplitude_mm):
    y, dr = s1002_uic60
    harmonic = float(equivalent_conicity(y, dr, amplitude_mm * 1e-3))
    klingel = klingel_conicity(y, dr, amplitude_mm * 1e-3, nominal_radius_m=0.46,
                               half_contact_distance_m=0.75)
    assert harmonic == pytest.approx(klingel, abs=0.005)
    # plausibility of the level for new S1002 on UIC60 1:40 at 1435 mm: 0.1-0.3
    assert 0.1 < harmonic < 0.3


def test_lm_chn60_is_close_to_its_tread_slope():
    # the (approximate) LM tread is a 1:20 line near the rolling circle: below flange contact
    # gamma_e must be 0.05 within the crown-roll factor 1/(1 - lambda (r0 + R) / e0) of a few %
    geometry = ContactGeometry("LM", "CHN60", WheelsetTrack(rail_inclination_rad=1 / 40))
    y = np.linspace(-0.004, 0.004, 81)
    dr = contact_table(geometry, y).rolling_radius_difference_m
    harmonic = float(equivalent_conicity(y, dr, 3e-3))
    klingel = klingel_conicity(y, dr, 3e-3, nominal_radius_m=0.46, half_contact_distance_m=0.75)
    assert harmonic == pytest.approx(klingel, abs=0.005)
    assert harmonic == pytest.approx(0.05, rel=0.15)
