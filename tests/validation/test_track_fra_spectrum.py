"""FRA irregularity realisations against the FRA spectrum (FRA_SPECTRA).

The vertical-profile spectrum S = k Av Oc^2 / (O^2 (O^2 + Oc^2)), k = 0.25, Oc = 0.8245 rad/m,
Av per class [read] is written out here independently of the package; the alignment and cross-
level coefficients are the package's [recalled] table, checked through its own formula.

References
----------
FRA_SPECTRA
"""

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import welch

from trainsim3d.track.irregularity import COMPONENTS, fra_band_variance, fra_irregularity, fra_psd

AV_CM2 = {1: 1.2107, 2: 1.0181, 3: 0.6816, 4: 0.5376, 5: 0.2095, 6: 0.0339}  # FRA_SPECTRA


def reference_vertical_psd(omega, track_class):
    """m^2 / (rad/m): cm^2 -> m^2 is 1e-4."""
    oc = 0.8245
    return 1e-4 * 0.25 * AV_CM2[track_class] * oc ** 2 / (omega ** 2 * (omega ** 2 + oc ** 2))


@pytest.mark.parametrize("track_class", [1, 4, 6])
def test_package_vertical_spectrum_is_the_published_formula(track_class):
    omega = np.logspace(-2, 1, 50)
    assert np.allclose(fra_psd(omega, track_class=track_class), reference_vertical_psd(omega, track_class),
                       rtol=1e-14, atol=0)


@pytest.mark.parametrize("component", COMPONENTS)
def test_band_variance_closed_form_against_quadrature(component):
    lo, hi = 2 * np.pi / 304.8, 2 * np.pi / 1.524
    ref = quad(lambda o: float(fra_psd(o, track_class=3, component=component)), lo, hi,
               epsrel=1e-12, limit=200)[0]
    assert fra_band_variance(lo, hi, track_class=3, component=component) == pytest.approx(ref, rel=1e-10)


# Wavelength band over which the Welch estimate is compared: 2.5-100 m, inside the generated
# 2-200 m band (edges excluded because Welch's Hann window leaks power across the band edges).
LAMBDA_LO, LAMBDA_HI = 2.5, 100.0
# Tolerance on the mean ratio estimate/target in each of 10 log-spaced bins: with 20 km of track
# and 1 km segments (about 39 half-overlapping segments) and at least 5 frequency lines per bin,
# the relative standard error of a bin is about 1/sqrt(5 * 30) = 8 %; 25 % is three of them.
BIN_TOLERANCE = 0.25


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("component", COMPONENTS)
def test_welch_estimate_matches_the_fra_spectrum(seed, component):
    spacing, track_class = 0.25, 5
    irr = fra_irregularity(0.0, 20000.0, track_class=track_class, seed=seed, wavelength_min_m=2.0,
                           wavelength_max_m=200.0, spacing_m=spacing)
    values = getattr(irr.at(irr.s_m), f"{component}_m")
    f, p = welch(values, fs=1 / spacing, nperseg=4000)
    omega, estimate = 2 * np.pi * f[1:], p[1:] / (2 * np.pi)  # per cycle/m -> per rad/m
    target = fra_psd(omega, track_class=track_class, component=component)
    if component == "vertical_profile":
        target = reference_vertical_psd(omega, track_class)
    edges = np.logspace(np.log10(2 * np.pi / LAMBDA_HI), np.log10(2 * np.pi / LAMBDA_LO), 11)
    which = np.digitize(omega, edges)
    for b in range(1, 11):
        ratio = np.mean(estimate[which == b] / target[which == b])
        assert abs(ratio - 1) < BIN_TOLERANCE, (b, ratio)


@pytest.mark.parametrize("seed", [1, 7])
@pytest.mark.parametrize("component", COMPONENTS)
def test_rms_equals_the_integral_of_the_spectrum(seed, component):
    lam_lo, lam_hi = 1.524, 304.8
    irr = fra_irregularity(0.0, 5000.0, track_class=4, seed=seed, wavelength_min_m=lam_lo,
                           wavelength_max_m=lam_hi, spacing_m=0.25)
    values = getattr(irr.at(irr.s_m), f"{component}_m")
    variance = quad(lambda o: float(fra_psd(o, track_class=4, component=component)),
                    2 * np.pi / lam_hi, 2 * np.pi / lam_lo, epsrel=1e-12, limit=200)[0]
    # 5000 m is one period of the realisation: by Parseval the mean square equals the band
    # variance to round-off (the bin variances are exact integrals of the spectrum)
    assert np.sqrt(np.mean(values ** 2)) == pytest.approx(np.sqrt(variance), rel=1e-9)
    # a 1 km window of it is a sample: its RMS scatters about the integral (long waves dominate);
    # within a factor 2 for these seeds and components
    part = values[:4000]
    assert 0.5 < np.sqrt(np.mean(part ** 2)) / np.sqrt(variance) < 2.0
