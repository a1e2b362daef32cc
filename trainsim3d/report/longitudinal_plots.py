"""PNG plots of a 1-D run: speed, coupler-force heat map, extremes per coupler."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_longitudinal(result, worst: dict, directory: str | Path, *, title: str = "") -> list:
    """Write ``speed.png``, ``speed_heatmap.png`` and, for a train with couplers,
    ``coupler_heatmap.png`` and ``coupler_extremes.png``.

    Text is drawn as typed: a scenario name with ``$`` is not read as mathtext.
    """
    with plt.rc_context({"text.parse_math": False}):
        return _plot_longitudinal(result, worst, Path(directory), title=title)


def _plot_longitudinal(result, worst: dict, directory: Path, *, title: str) -> list:
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    paths.append(_line_plot(result.t_s, [(result.speed_mps[:, 0] * 3.6, "-", "lead vehicle"),
                                         (result.speed_mps[:, -1] * 3.6, "--", "last vehicle")],
                            directory / "speed.png", xlabel="time (s)", ylabel="speed (km/h)",
                            title=f"{title}: speed" if title else "speed"))

    paths.append(_heatmap(result.t_s, result.speed_mps * 3.6, directory / "speed_heatmap.png",
                          title="speed along the train (km/h)", label="km/h",
                          ylabel="vehicle number (from the front)", cmap="viridis"))
    if result.coupler_force_n.shape[1] == 0:  # a single vehicle: no coupler to draw
        return paths
    limit = float(np.max(np.abs(result.coupler_force_n))) / 1e3 or 1.0
    paths.append(_heatmap(result.t_s, result.coupler_force_n / 1e3,
                          directory / "coupler_heatmap.png",
                          title="coupler force along the train (kN, tension positive)",
                          label="kN", ylabel="coupler number (from the front)", cmap="RdBu_r",
                          limits=(-limit, limit)))

    tension = np.array([e.force_n for e in worst["all_tension"]]) / 1e3
    compression = np.array([e.force_n for e in worst["all_compression"]]) / 1e3
    couplers = np.arange(1, len(tension) + 1)
    paths.append(_line_plot(couplers, [(tension, "-", "max tension"),
                                       (compression, "-", "max compression")],
                            directory / "coupler_extremes.png",
                            xlabel="coupler number (from the front)", ylabel="force (kN)",
                            title="largest coupler forces per coupler", zero_line=True))
    return paths


def _heatmap(t_s, values, path, *, title, label, ylabel, cmap, limits=(None, None)):
    """Time (x) against position in the train (y) as colours; one PNG."""
    fig, ax = plt.subplots(figsize=(9, 5))
    image = ax.imshow(values.T, aspect="auto", origin="lower", cmap=cmap, vmin=limits[0],
                      vmax=limits[1], extent=[t_s[0], t_s[-1], 0.5, values.shape[1] + 0.5],
                      interpolation="nearest")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    fig.colorbar(image, ax=ax, label=label)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _line_plot(x, series, path, *, xlabel, ylabel, title, zero_line=False):
    """Curves ``(values, style, label)`` against *x*; one PNG."""
    fig, ax = plt.subplots(figsize=(9, 4))
    for values, style, label in series:
        ax.plot(x, values, style, label=label)
    if zero_line:
        ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
