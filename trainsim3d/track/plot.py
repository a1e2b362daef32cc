"""Pictures of a route and of an irregularity realisation (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trainsim3d.track.alignment import Alignment
from trainsim3d.track.irregularity import (COMPONENTS, TrackIrregularity, estimate_psd,
                                           fra_psd)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _as_typed():
    """Context in which text is drawn as typed: a route name with ``$`` is not mathtext."""
    return _pyplot().rc_context({"text.parse_math": False})


def plot_route(alignment: Alignment, path: str | Path, *, spacing_m: float = 1.0) -> Path:
    """Plan view, curvature, cant and vertical profile against kilometre point, to a PNG."""
    with _as_typed():
        return _plot_route(alignment, Path(path), spacing_m=spacing_m)


def _plot_route(alignment: Alignment, path: Path, *, spacing_m: float) -> Path:
    plt = _pyplot()
    n = max(2, int(np.ceil(alignment.length_m / spacing_m)) + 1)
    s = np.linspace(alignment.start_m, alignment.end_m, n)
    xyz = alignment.position(s)
    km = s / 1000.0
    fig, axes = plt.subplots(4, 1, figsize=(9, 11), constrained_layout=True)
    axes[0].plot(xyz[:, 0], xyz[:, 1])
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[0].set(xlabel="x (m)", ylabel="y (m)", title=f"{alignment.name}: plan view")
    joints = alignment.position(alignment.joints_m) if alignment.joints_m.size else None
    if joints is not None:
        axes[0].plot(joints[:, 0], joints[:, 1], "k.", ms=4, label="element joints")
        axes[0].legend(loc="best")
    axes[1].plot(km, 1000.0 * alignment.curvature(s))
    axes[1].set(ylabel="curvature (1/km)\n> 0: left", title="curvature")
    axes[2].plot(km, 1000.0 * alignment.cant(s))
    axes[2].set(ylabel="cant (mm)\n> 0: right rail up", title="cant")
    ax = axes[3]
    ax.plot(km, alignment.elevation(s), label="elevation")
    ax.set(xlabel="kilometre point (km)", ylabel="elevation (m)", title="vertical profile")
    twin = ax.twinx()
    twin.plot(km, 1000.0 * alignment.gradient(s), "C1", label="gradient")
    twin.set_ylabel("gradient (permille)")
    for a in axes[1:]:
        a.grid(True, alpha=0.3)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_irregularity(irregularity: TrackIrregularity, path: str | Path, *, track_class: int,
                      wavelength_min_m: float, wavelength_max_m: float,
                      segment_m: float = 1024.0) -> Path:
    """Realisation of each component and its Welch spectrum over the FRA target, to a PNG.

    References
    ----------
    FRA_SPECTRA
    """
    with _as_typed():
        return _plot_irregularity(irregularity, Path(path), track_class=track_class,
                                  wavelength_min_m=wavelength_min_m,
                                  wavelength_max_m=wavelength_max_m, segment_m=segment_m)


def _plot_irregularity(irregularity: TrackIrregularity, path: Path, *, track_class: int,
                       wavelength_min_m: float, wavelength_max_m: float,
                       segment_m: float) -> Path:
    plt = _pyplot()
    s = irregularity.s_m
    spacing = float(s[1] - s[0])
    rails = irregularity.at(s)
    fig, axes = plt.subplots(len(COMPONENTS), 2, figsize=(12, 11), constrained_layout=True)
    for row, name in enumerate(COMPONENTS):
        values = getattr(rails, f"{name}_m")
        axes[row, 0].plot(s / 1000.0, 1000.0 * values, lw=0.6)
        axes[row, 0].set(ylabel=f"{name.replace('_', ' ')} (mm)")
        omega, psd = estimate_psd(values, spacing_m=spacing, segment_m=segment_m)
        band = (omega >= 2 * np.pi / wavelength_max_m) & (omega <= 2 * np.pi / wavelength_min_m)
        axes[row, 1].loglog(omega[band], psd[band], lw=0.8, label="Welch estimate")
        axes[row, 1].loglog(omega[band], fra_psd(omega[band], track_class=track_class,
                                                 component=name), "k--",
                            label=f"FRA class {track_class}")
        axes[row, 1].set(ylabel="S (m^2 / (rad/m))")
        axes[row, 1].legend(loc="lower left")
        axes[row, 1].grid(True, which="both", alpha=0.3)
    axes[-1, 0].set_xlabel("kilometre point (km)")
    axes[-1, 1].set_xlabel("spatial frequency (rad/m)")
    axes[0, 0].set_title(irregularity.source)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
