"""Track irregularities: FRA spectra, random realisations, measured files and local defects.

Four track quantities are described on each kilometre point ``s``:

- vertical profile ``zv = (z_left + z_right) / 2`` (m, up positive),
- cross level ``zc = z_right - z_left`` (m, the sign of cant: right rail higher is positive),
- alignment ``ya = (y_left + y_right) / 2`` (m, to the left positive, the track's lateral axis),
- gauge deviation ``yg = y_left - y_right`` (m, widening positive).

so that ``z_left = zv - zc/2``, ``z_right = zv + zc/2``, ``y_left = ya + yg/2``,
``y_right = ya - yg/2``. A :class:`TrackIrregularity` holds the four rail values on a grid plus
analytic :class:`LocalDefect` shapes, all superposed.

Spectra (one-sided in the spatial angular frequency ``Omega`` (rad/m), so that the variance in a
band is ``integral S dOmega``), FRA track classes 1-6:

- vertical profile ``S = k Av Oc^2 / (O^2 (O^2 + Oc^2))`` [FRA_SPECTRA, read],
- alignment ``S = k Aa Oc^2 / (O^2 (O^2 + Oc^2))``,
- cross level and gauge ``S = 4 k Av Oc^2 / ((O^2 + Oc^2)(O^2 + Os^2))``,

with ``k = 0.25``, ``Oc = 0.8245 rad/m`` and ``A`` in cm^2 rad/m. ``Av`` is read from the FRA
spectra; ``Aa`` and ``Os`` are the values of the American (FRA) spectra as tabulated in Zhai,
*Vehicle-Track Coupled Dynamics*, Springer 2020, chapter on track irregularities [recalled: not
checked against the primary FRA text]. Applying the cross-level form to gauge follows the same
source's usage and is an assumption.

References
----------
FRA_SPECTRA
ZHAI_2020
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import NamedTuple

import numpy as np

from trainsim3d.errors import InputError, unknown_name_error
from trainsim3d.params.csvfile import cell_float, read_csv_table

CM2_TO_M2 = 1e-4
FRA_K = 0.25
FRA_OMEGA_C_RADPM = 0.8245
FRA_WAVELENGTH_MIN_M = 1.524
FRA_WAVELENGTH_MAX_M = 304.8
COMPONENTS = ("vertical_profile", "alignment", "cross_level", "gauge")


@dataclass(frozen=True)
class FraClass:
    """Coefficients of one FRA track class (``A`` in cm^2 rad/m, ``Omega`` in rad/m).

    References
    ----------
    FRA_SPECTRA
    """

    av_cm2_radpm: float
    aa_cm2_radpm: float
    omega_s_radpm: float


FRA_CLASSES: dict[int, FraClass] = {
    1: FraClass(1.2107, 3.3634, 0.6046),
    2: FraClass(1.0181, 1.2107, 0.9308),
    3: FraClass(0.6816, 0.4128, 0.8520),
    4: FraClass(0.5376, 0.3027, 1.1312),
    5: FraClass(0.2095, 0.0762, 0.8209),
    6: FraClass(0.0339, 0.0339, 0.4380),
}
"""Av of the FRA spectra [read]; Aa and Omega_s [recalled] (see the module docstring)."""


def _fra_class(track_class: int) -> FraClass:
    if track_class not in FRA_CLASSES:
        raise InputError(f"FRA track class {track_class!r} is not valid; valid: 1-6")
    return FRA_CLASSES[track_class]


def _check_component(component: str) -> None:
    if component not in COMPONENTS:
        raise unknown_name_error("irregularity component", component, COMPONENTS)


def fra_psd(omega_radpm, *, track_class: int, component: str = "vertical_profile"):
    """FRA spectral density ``S(Omega)`` in m^2/(rad/m) (one-sided; formulas in module doc).

    Parameters
    ----------
    omega_radpm : array_like
        Spatial angular frequency ``2 pi / wavelength`` (rad/m), > 0.
    track_class : int
        FRA class 1 (worst) to 6 (best).
    component : str
        ``"vertical_profile"``, ``"alignment"``, ``"cross_level"`` or ``"gauge"``.

    References
    ----------
    FRA_SPECTRA
    """
    _check_component(component)
    coeffs = _fra_class(track_class)
    omega2 = np.asarray(omega_radpm, dtype=float) ** 2
    oc2 = FRA_OMEGA_C_RADPM ** 2
    if component in ("vertical_profile", "alignment"):
        a = coeffs.av_cm2_radpm if component == "vertical_profile" else coeffs.aa_cm2_radpm
        return CM2_TO_M2 * FRA_K * a * oc2 / (omega2 * (omega2 + oc2))
    os2 = coeffs.omega_s_radpm ** 2
    return CM2_TO_M2 * 4.0 * FRA_K * coeffs.av_cm2_radpm * oc2 / ((omega2 + oc2) * (omega2 + os2))


def fra_band_variance(omega_low_radpm, omega_high_radpm, *, track_class: int,
                      component: str = "vertical_profile"):
    """Variance (m^2) of an FRA irregularity in ``[Omega_low, Omega_high]``, in closed form.

    ``integral Oc^2 / (O^2 (O^2 + Oc^2)) dO = -1/O - atan(O/Oc)/Oc`` and, by partial fractions,
    ``integral Oc^2 / ((O^2 + Oc^2)(O^2 + Os^2)) dO
    = Oc^2 / (Os^2 - Oc^2) (atan(O/Oc)/Oc - atan(O/Os)/Os)``.

    References
    ----------
    FRA_SPECTRA
    """
    _check_component(component)
    coeffs = _fra_class(track_class)
    lo = np.asarray(omega_low_radpm, dtype=float)
    hi = np.asarray(omega_high_radpm, dtype=float)
    oc = FRA_OMEGA_C_RADPM
    if component in ("vertical_profile", "alignment"):
        a = coeffs.av_cm2_radpm if component == "vertical_profile" else coeffs.aa_cm2_radpm

        def anti(o):
            return -1.0 / o - np.arctan(o / oc) / oc
        return CM2_TO_M2 * FRA_K * a * (anti(hi) - anti(lo))
    os_ = coeffs.omega_s_radpm

    def anti(o):
        if abs(os_ - oc) < 1e-12:  # double pole: limit of the partial fractions
            return 0.5 * (np.arctan(o / oc) / oc + o / (o * o + oc * oc))
        return oc * oc / (os_ * os_ - oc * oc) * (np.arctan(o / oc) / oc - np.arctan(o / os_) / os_)
    return CM2_TO_M2 * 4.0 * FRA_K * coeffs.av_cm2_radpm * (anti(hi) - anti(lo))


def spectral_realisation(variance_per_bin_m2, *, seed_sequence: np.random.SeedSequence):
    """Random-phase harmonic series on an FFT grid: ``x_j = sum a_k cos(O_k s_j + phi_k)``.

    ``a_k = sqrt(2 var_k)`` with ``var_k`` the variance of bin ``k`` (index 0..n/2 of an
    ``n``-point real FFT); phases uniform in ``[0, 2 pi)`` from *seed_sequence*. This is the
    spectral-representation method (Shinozuka & Jan, J. Sound Vib. 25, 1972) evaluated with an
    inverse FFT; by Parseval the mean square over the ``n`` points equals ``sum var_k``.

    Returns the ``n = 2 (len - 1)`` samples.

    References
    ----------
    SHINOZUKA_JAN_1972
    """
    var = np.asarray(variance_per_bin_m2, dtype=float)
    n = 2 * (var.size - 1)
    rng = np.random.default_rng(seed_sequence)
    phase = rng.uniform(0.0, 2.0 * np.pi, var.size)
    spectrum = np.sqrt(2.0 * var) * np.exp(1j * phase) * (0.5 * n)
    spectrum[0] = 0.0
    spectrum[-1] = 0.0  # no energy at the Nyquist bin (band limits keep it empty)
    return np.fft.irfft(spectrum, n)


class RailValues(NamedTuple):
    """Irregularity of each rail (m): vertical up positive, lateral to the left positive."""

    left_vertical_m: np.ndarray
    right_vertical_m: np.ndarray
    left_lateral_m: np.ndarray
    right_lateral_m: np.ndarray

    @property
    def vertical_profile_m(self):
        return 0.5 * (self.left_vertical_m + self.right_vertical_m)

    @property
    def cross_level_m(self):
        return self.right_vertical_m - self.left_vertical_m

    @property
    def alignment_m(self):
        return 0.5 * (self.left_lateral_m + self.right_lateral_m)

    @property
    def gauge_m(self):
        return self.left_lateral_m - self.right_lateral_m


def rails_from_components(*, vertical_profile_m, cross_level_m, alignment_m, gauge_m) -> RailValues:
    """Rail values from the four track quantities (definitions in the module docstring)."""
    return RailValues(vertical_profile_m - 0.5 * cross_level_m,
                      vertical_profile_m + 0.5 * cross_level_m,
                      alignment_m + 0.5 * gauge_m, alignment_m - 0.5 * gauge_m)


# --- local defects ---

def fading_cosine(x_m, *, amplitude_m: float, length_m: float, decay_1pm2: float):
    """Fading roughness ``a cos(2 pi x / L) / (1 + b x^2)`` of PASSENGER_BRAKING Figure 26 (x from
    centre).

    References
    ----------
    PASSENGER_BRAKING
    """
    x = np.asarray(x_m, dtype=float)
    return amplitude_m * np.cos(2.0 * np.pi * x / length_m) / (1.0 + decay_1pm2 * x * x)


def sine_wave(x_m, *, amplitude_m: float, length_m: float):
    """Roughness ``a sin(2 pi x / L)`` of PASSENGER_BRAKING Figure 27 (x from its start).

    References
    ----------
    PASSENGER_BRAKING
    """
    return amplitude_m * np.sin(2.0 * np.pi * np.asarray(x_m, dtype=float) / length_m)


def triangular(x_m, *, amplitude_m: float, half_length_m: float):
    """Symmetric V shape ``a (1 - |x| / h)`` for ``|x| <= h``: a dip (a < 0) or a kink.

    Its slope jumps by ``2 a / h`` at the centre: the dip angle of a dipped rail joint (the
    geometry of the dipped-joint studies of Jenkins et al., Railway Engineering Journal 1974)
    or the kink angle of a lateral misalignment.

    References
    ----------
    JENKINS_1974
    """
    x = np.abs(np.asarray(x_m, dtype=float))
    return np.where(x <= half_length_m, amplitude_m * (1.0 - x / half_length_m), 0.0)


@dataclass(frozen=True)
class DefectShape:
    """A registered local-defect shape: evaluator, default direction, support and origin."""

    evaluate: Callable
    component: str  # "vertical" or "lateral"
    centred: bool   # x measured from position_m (True) or from the defect start (False)
    doc: str


DEFECT_SHAPES: dict[str, DefectShape] = {
    "fading_cosine": DefectShape(
        lambda x, d: fading_cosine(x, amplitude_m=d.amplitude_m, length_m=d.length_m,
                                   decay_1pm2=d.decay_1pm2),
        "lateral", True, "PASSENGER_BRAKING Figure 26, type 1"),
    "sine_wave": DefectShape(
        lambda x, d: sine_wave(x, amplitude_m=d.amplitude_m, length_m=d.length_m),
        "lateral", False, "PASSENGER_BRAKING Figure 27, type 2"),
    "dipped_joint": DefectShape(
        lambda x, d: triangular(x, amplitude_m=-abs(d.amplitude_m), half_length_m=d.length_m / 2),
        "vertical", True, "V-shaped dip of depth |amplitude| over length_m"),
    "lateral_kink": DefectShape(
        lambda x, d: triangular(x, amplitude_m=d.amplitude_m, half_length_m=d.length_m / 2),
        "lateral", True, "V-shaped lateral offset over length_m"),
}


@dataclass(frozen=True)
class LocalDefect:
    """A local defect superposed on the irregularity.

    Parameters
    ----------
    shape
        Name in :data:`DEFECT_SHAPES`: ``"fading_cosine"``, ``"sine_wave"``, ``"dipped_joint"``,
        ``"lateral_kink"``.
    position_m
        Kilometre point of the centre (centred shapes) or the start (``sine_wave``).
    amplitude_m
        ``a`` (m); for ``dipped_joint`` the depth.
    length_m
        ``L`` (m): wavelength of the PASSENGER_BRAKING shapes, total length of the V shapes.
    decay_1pm2
        ``b`` (1/m^2) of ``fading_cosine``.
    extent_m
        Half-width of the support of ``fading_cosine`` (default ``1.25 L``, where the cosine is
        zero, so the cut is continuous) or the length of ``sine_wave`` (default ``L``).
    component
        ``"vertical"`` or ``"lateral"``; default from the shape.
    rail
        ``"left"``, ``"right"`` or ``"both"`` (the same shape on both rails, as in
        PASSENGER_BRAKING).

    References
    ----------
    PASSENGER_BRAKING
    """

    shape: str
    position_m: float
    amplitude_m: float
    length_m: float
    decay_1pm2: float = 0.0
    extent_m: float | None = None
    component: str | None = None
    rail: str = "both"

    def __post_init__(self):
        if self.shape not in DEFECT_SHAPES:
            raise unknown_name_error("defect shape", self.shape, DEFECT_SHAPES)
        if not self.length_m > 0:
            raise InputError(f"defect '{self.shape}' at {self.position_m} m: length_m must be "
                             f"> 0, got {self.length_m}")
        if self.decay_1pm2 < 0:
            raise InputError(f"defect '{self.shape}' at {self.position_m} m: decay_1pm2 must be "
                             f">= 0, got {self.decay_1pm2}")
        if self.component not in (None, "vertical", "lateral"):
            raise InputError(f"defect '{self.shape}': component '{self.component}' is not valid;"
                             " valid: vertical, lateral")
        if self.rail not in ("left", "right", "both"):
            raise InputError(f"defect '{self.shape}': rail '{self.rail}' is not valid; valid: "
                             "left, right, both")

    @property
    def direction(self) -> str:
        return self.component or DEFECT_SHAPES[self.shape].component

    def value(self, s_m) -> np.ndarray:
        """Defect value (m) at kilometre points *s_m* (zero outside its support)."""
        spec = DEFECT_SHAPES[self.shape]
        x = np.asarray(s_m, dtype=float) - self.position_m
        if spec.centred:
            half = self.extent_m if self.extent_m is not None else (
                1.25 * self.length_m if self.shape == "fading_cosine" else 0.5 * self.length_m)
            inside = np.abs(x) <= half
        else:
            span = self.extent_m if self.extent_m is not None else self.length_m
            inside = (x >= 0) & (x <= span)
        return np.where(inside, spec.evaluate(x, self), 0.0)


@dataclass(frozen=True, eq=False)
class TrackIrregularity:
    """Rail irregularities sampled on a grid plus analytic local defects, superposed.

    Between grid points the values are interpolated linearly; outside the grid the sampled part
    is zero. ``defects`` add their analytic shapes everywhere.
    """

    s_m: np.ndarray
    left_vertical_m: np.ndarray
    right_vertical_m: np.ndarray
    left_lateral_m: np.ndarray
    right_lateral_m: np.ndarray
    defects: tuple = field(default_factory=tuple)
    source: str = ""

    def at(self, s_m) -> RailValues:
        """The four rail values (m) at kilometre points *s_m* (vectorised)."""
        s = np.asarray(s_m, dtype=float)
        values = [np.interp(s, self.s_m, v, left=0.0, right=0.0) if self.s_m.size else
                  np.zeros(s.shape) for v in (self.left_vertical_m, self.right_vertical_m,
                                              self.left_lateral_m, self.right_lateral_m)]
        for defect in self.defects:
            d = defect.value(s)
            offset = 0 if defect.direction == "vertical" else 2
            if defect.rail in ("left", "both"):
                values[offset] = values[offset] + d
            if defect.rail in ("right", "both"):
                values[offset + 1] = values[offset + 1] + d
        return RailValues(*values)

    def with_defects(self, *defects: LocalDefect) -> TrackIrregularity:
        """A copy with *defects* added to the existing ones."""
        return replace(self, defects=self.defects + tuple(defects))

    def __add__(self, other: TrackIrregularity) -> TrackIrregularity:
        """Superpose two irregularities on the union of their grids."""
        if not isinstance(other, TrackIrregularity):
            return NotImplemented
        grid = np.union1d(self.s_m, other.s_m)
        mine = self._sampled(grid)
        theirs = other._sampled(grid)
        return TrackIrregularity(grid, *(a + b for a, b in zip(mine, theirs)),
                                 defects=self.defects + other.defects,
                                 source=" + ".join(x for x in (self.source, other.source) if x))

    def _sampled(self, s: np.ndarray) -> list[np.ndarray]:
        return [np.interp(s, self.s_m, v, left=0.0, right=0.0)
                for v in (self.left_vertical_m, self.right_vertical_m, self.left_lateral_m,
                          self.right_lateral_m)]


def no_irregularity() -> TrackIrregularity:
    """Perfect track (add defects with :meth:`TrackIrregularity.with_defects`)."""
    empty = np.zeros(0)
    return TrackIrregularity(empty, empty, empty, empty, empty, source="none")


def fra_irregularity(start_m: float, end_m: float, *, track_class: int, seed: int,
                     wavelength_min_m: float = FRA_WAVELENGTH_MIN_M,
                     wavelength_max_m: float = FRA_WAVELENGTH_MAX_M, spacing_m: float = 0.25,
                     components: Iterable[str] = COMPONENTS) -> TrackIrregularity:
    """A random realisation of the FRA spectra on ``[start_m, end_m]``, reproducible by seed.

    The realisation is periodic over a grid of at least ``max(end - start, 4 lambda_max)``; the
    variance of each FFT bin is the closed-form integral of the spectrum over the bin clipped to
    the band ``[2 pi / lambda_max, 2 pi / lambda_min]`` (:func:`fra_band_variance`), so the mean
    square over one period equals the band variance exactly. Each component draws its phases
    from its own child of ``SeedSequence(seed)``: leaving a component out does not change the
    others. Components not listed are zero.

    References
    ----------
    FRA_SPECTRA
    """
    if not end_m > start_m:
        raise InputError(f"irregularity range: end_m {end_m} must exceed start_m {start_m}")
    if not (0 < spacing_m and 2 * spacing_m < wavelength_min_m < wavelength_max_m):
        raise InputError(f"irregularity band: need 0 < 2 spacing_m ({2 * spacing_m} m) < "
                         f"wavelength_min_m ({wavelength_min_m} m) < wavelength_max_m "
                         f"({wavelength_max_m} m)")
    components = tuple(components)
    for name in components:
        _check_component(name)
    _fra_class(track_class)
    n = int(math.ceil(max(end_m - start_m, 4.0 * wavelength_max_m) / spacing_m))
    n += n % 2
    d_omega = 2.0 * np.pi / (n * spacing_m)
    k = np.arange(n // 2 + 1)
    lo = np.clip((k - 0.5) * d_omega, 2 * np.pi / wavelength_max_m, 2 * np.pi / wavelength_min_m)
    hi = np.clip((k + 0.5) * d_omega, 2 * np.pi / wavelength_max_m, 2 * np.pi / wavelength_min_m)
    children = np.random.SeedSequence(seed).spawn(len(COMPONENTS))
    values = {}
    for name, child in zip(COMPONENTS, children):
        if name not in components:
            values[name] = np.zeros(n)
            continue
        var = fra_band_variance(lo, hi, track_class=track_class, component=name)  # 0 off band
        values[name] = spectral_realisation(var, seed_sequence=child)
    grid = start_m + spacing_m * np.arange(n)
    keep = grid <= end_m + 1e-9 * spacing_m
    rails = rails_from_components(**{f"{c}_m": values[c][keep] for c in COMPONENTS})
    return TrackIrregularity(grid[keep], *rails,
                             source=f"FRA class {track_class}, seed {seed}, "
                                    f"{wavelength_min_m}-{wavelength_max_m} m")


MEASURED_COLUMNS = ("left_vertical", "right_vertical", "left_lateral", "right_lateral")
_UNIT_FACTORS = {"m": 1.0, "mm": 1e-3}


def read_measured_irregularity(path: str | Path) -> TrackIrregularity:
    """Read measured rail irregularities from a CSV file.

    Columns: ``s_m`` (or ``km``) and ``left_vertical``, ``right_vertical``, ``left_lateral``,
    ``right_lateral`` each with a unit suffix ``_m`` or ``_mm`` (vertical up, lateral to the left
    positive). Kilometre points must increase strictly; errors name the file, row and column.
    """
    path = Path(path)
    table = read_csv_table(path)
    header, rows = table.header, table.rows
    if "s_m" in header:
        s_col, s_factor = header.index("s_m"), 1.0
    elif "km" in header:
        s_col, s_factor = header.index("km"), 1000.0
    else:
        raise InputError(f"{path}: needs a position column s_m or km; got {','.join(header)}")
    cols, factors = [], []
    for name in MEASURED_COLUMNS:
        found = [(header.index(f"{name}_{u}"), f) for u, f in _UNIT_FACTORS.items()
                 if f"{name}_{u}" in header]
        if not found:
            raise InputError(f"{path}: missing column {name}_m (or {name}_mm); got "
                             f"{','.join(header)}")
        cols.append(found[0][0])
        factors.append(found[0][1])
    data = np.empty((len(rows), 5))
    for r in range(len(rows)):
        for j, c in enumerate([s_col] + cols):
            data[r, j] = cell_float(table.cell(r, header[c]), where=table.where(r, header[c]))
    if len(rows) < 2:
        raise InputError(f"{path}: needs at least two rows of data")
    s = data[:, 0] * s_factor
    bad = np.nonzero(np.diff(s) <= 0)[0]
    if bad.size:
        raise InputError(f"{path}: row {table.lines[bad[0] + 1]}: position {s[bad[0] + 1]} m "
                         f"does not increase after {s[bad[0]]} m")
    return TrackIrregularity(s, *(data[:, j + 1] * factors[j] for j in range(4)),
                             source=str(path))


def estimate_psd(values_m, *, spacing_m: float, segment_m: float = 1024.0):
    """Welch estimate of a one-sided spectral density in m^2/(rad/m) against ``Omega`` (rad/m).

    ``scipy.signal.welch`` (Hann window, 50 % overlap) gives ``P(f)`` per cycle/m; the density per
    rad/m is ``P / (2 pi)`` at ``Omega = 2 pi f``.
    """
    from scipy.signal import welch

    values = np.asarray(values_m, dtype=float)
    nperseg = min(values.size, int(round(segment_m / spacing_m)))
    f, p = welch(values, fs=1.0 / spacing_m, nperseg=nperseg, detrend="constant")
    return 2.0 * np.pi * f[1:], p[1:] / (2.0 * np.pi)
