"""Files of a 3-D run: ``wheels.csv`` (and ``couplers3d.csv`` with 3-D couplers), PNG plots
of the main histories and ``report.html``.

Histories are ``{column: 1-D array}`` with ``time_s`` and ``distance_m`` first and the per-wheel
and per-wheelset columns in the output naming (``v{V}_ws{W}_{left|right}_{Q|Y}_kN``,
``v{V}_ws{W}_y_mm``, ...). The scene pictures come from :mod:`trainsim3d.report.scene3d`.
"""

from __future__ import annotations

import csv
import html
import json
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from trainsim3d.errors import InputError
from trainsim3d.outputs import write_folder_atomically

FIRST_COLUMNS = ("time_s", "distance_m")


def write_wheels_csv(histories: Mapping[str, np.ndarray], path: str | Path) -> Path:
    """Write the histories as CSV: ``time_s``, ``distance_m``, then every other column sorted.

    Numbers are written with 9 significant digits (repr-exact is not needed: the solver's
    tolerances are 1e-6 relative).
    """
    for key in FIRST_COLUMNS:
        if key not in histories:
            raise InputError(f"wheels.csv: the histories have no '{key}' column")
    n = len(histories["time_s"])
    for key, values in histories.items():
        if len(values) != n:
            raise InputError(f"wheels.csv: column '{key}' has {len(values)} samples, "
                             f"time_s has {n}")
    columns = list(FIRST_COLUMNS) + sorted(k for k in histories if k not in FIRST_COLUMNS)
    data = np.column_stack([np.asarray(histories[c], dtype=float) for c in columns])
    path = Path(path)
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(columns)
        for row in data:
            writer.writerow([f"{v:.9g}" for v in row])
    return path


def _columns(histories: Mapping[str, np.ndarray], pattern: str) -> list[str]:
    rx = re.compile(pattern)
    return sorted(k for k in histories if rx.match(k))


def _plot_group(histories, columns, *, ylabel: str, title: str, path: Path) -> Path | None:
    if not columns:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 4.5))
    x = np.asarray(histories["distance_m"], dtype=float)
    for c in columns:
        ax.plot(x, np.asarray(histories[c], dtype=float), lw=0.9, label=c)
    ax.set_xlabel("route position of vehicle 1 (m)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    if len(columns) <= 16:
        ax.legend(fontsize=7, ncol=4, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_3d_histories(histories: Mapping[str, np.ndarray], out_dir: str | Path, *,
                      title: str) -> list[Path]:
    """PNG plots of the main histories against the route position; return their paths."""
    out = Path(out_dir)
    groups = [
        (r"^v\d+_ws\d+_(left|right)_Q_kN$", "Q, wheel load (kN)", "wheel loads", "wheels_Q.png"),
        (r"^v\d+_ws\d+_(left|right)_Y_kN$", "Y, lateral force on the wheel (kN, + left)",
         "lateral wheel forces", "wheels_Y.png"),
        (r"^v\d+_ws\d+_y_mm$", "lateral displacement (mm, + left)",
         "wheelsets relative to the track", "wheelsets_y.png"),
        (r"^v\d+_ws\d+_yaw_mrad$", "yaw angle (mrad)", "wheelset yaw relative to the track",
         "wheelsets_yaw.png"),
        (r"^(v\d+_speed_kmh)$", "speed (km/h)", "vehicle speeds", "speeds.png"),
        (r"^(join\d+_force_kN|speed_control_force_kN)$", "force (kN, + tension / traction)",
         "longitudinal joins and speed holding", "longitudinal.png"),
    ]
    paths = []
    for pattern, ylabel, what, name in groups:
        p = _plot_group(histories, _columns(histories, pattern), ylabel=ylabel,
                        title=f"{title}: {what}", path=out / name)
        if p is not None:
            paths.append(p)
    dc = _derailment_columns(histories)
    if dc:
        p = _plot_group(dc | {"distance_m": histories["distance_m"]}, sorted(dc),
                        ylabel="Y/Q (flange-climb sign)", title=f"{title}: derailment "
                        "coefficients", path=out / "wheels_YQ.png")
        if p is not None:
            paths.append(p)
    return paths


def _derailment_columns(histories) -> dict[str, np.ndarray]:
    from trainsim3d.metrics.wheel_rail import derailment_coefficient
    from trainsim3d.metrics.wheels import wheel_columns

    out = {}
    for v, w, side in wheel_columns(histories):
        base = f"v{v}_ws{w}_{side}"
        dc = derailment_coefficient(np.asarray(histories[f"{base}_Y_kN"]) * 1e3,
                                    np.asarray(histories[f"{base}_Q_kN"]) * 1e3, side=side)
        out[f"{base}_YQ"] = np.where(np.isfinite(dc), dc, np.nan)
    return out


def _rows(header: Sequence[str], rows: Sequence[Sequence]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>"
                   for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def write_3d_report(metrics: Mapping, plots: Sequence[str | Path], out_dir: str | Path, *,
                    scene_files: Sequence[str] = ()) -> Path:
    """Write ``report.html`` linking the plots, the scene and the data files."""
    out = Path(out_dir)
    wheels = _rows(
        ["vehicle", "wheelset", "side", "outer", "max Q (kN)", "max |Y| (kN, signed)",
         "max Y/Q", "max Y/Q 2 m", "max unloading", "lifted"],
        [[w["vehicle"], w["wheelset"], w["side"], w["outer"], f"{w['max_Q_kN']:.1f}",
          f"{w['max_Y_kN']:.1f}", f"{w['max_derailment_coefficient']:.3f}",
          f"{w.get('max_derailment_coefficient_2m', float('nan')):.3f}",
          f"{w['max_unloading_rate']:.3f}", w["wheel_lifted"]] for w in metrics["wheels"]])
    settings = _rows(["setting", "value"], [[k, v] for k, v in metrics["settings"].items()])
    images = "".join(f'<p><img src="{html.escape(Path(p).name)}" style="max-width:100%"></p>'
                     for p in plots)
    scene = ""
    if scene_files:
        links = ", ".join(f'<a href="{html.escape(f)}">{html.escape(f)}</a>' for f in scene_files)
        png = [f for f in scene_files if f.endswith(".png")]
        scene = (f"<h2>Scene at the end of the run</h2><p>{links}</p>"
                 + "".join(f'<p><img src="{html.escape(f)}" style="max-width:100%"></p>'
                           for f in png))
    version = metrics["code_version"]
    page = f"""<html><head><meta charset="utf-8">
<title>{html.escape(metrics['scenario'])}</title>
<style>body{{font-family:sans-serif;max-width:1100px}} td,th{{padding:2px 8px;text-align:right}}
table{{border-collapse:collapse}} tr:nth-child(even){{background:#f3f3f3}}</style></head><body>
<h1>{html.escape(metrics['scenario'])} (3-D)</h1>
<p>{html.escape(str(metrics.get('source', '')))}</p>
<p>{metrics['vehicles']} vehicle(s) in 3-D: {metrics['bodies']} rigid bodies,
{metrics['contacts']} wheel-rail contacts; {metrics['duration_s']:g} s simulated after a
{metrics['settle_s']:g} s settle, in {metrics['wall_s']:.1f} s wall time.
Outer rail: {html.escape(str(metrics['outer_side']))}.
Data: <a href="wheels.csv">wheels.csv</a>, <a href="metrics.json">metrics.json</a>.</p>
<h2>Per-wheel maxima</h2>{wheels}
{scene}
<h2>Histories</h2>{images}
<h2>Settings</h2>{settings}
<p style="color:#666">trainsim3d {html.escape(str(version['trainsim3d']))}, git
{html.escape(str(version['git']))}, exudyn {html.escape(str(version.get('exudyn', '?')))},
Python {html.escape(str(version['python']))}.</p>
</body></html>
"""
    path = out / "report.html"
    path.write_text(page)
    return path


def write_3d_run(out: Path, histories: Mapping[str, np.ndarray], metrics: dict, *,
                 meshes=None, plots: bool = True) -> Path:
    """Write a 3-D run's folder: ``wheels.csv``, ``metrics.json`` and, with *plots*, the scene
    (``scene.glb``/``scene.png`` from *meshes*), the history plots and ``report.html``.

    Everything is written into a temporary sibling folder (``.NAME.partial-*``) that is
    renamed to *out* when complete; an existing *out* is replaced only then. A failure removes
    the temporary folder and leaves any previous *out* as it was
    (:func:`trainsim3d.outputs.write_folder_atomically`).
    """
    out = Path(out).resolve()

    def write(tmp: Path) -> None:
        write_wheels_csv(histories, tmp / "wheels.csv")
        files = ["wheels.csv", "metrics.json"]
        coupler_columns = _columns(histories, r"c\d+_")
        if coupler_columns:
            subset = {k: histories[k] for k in (*FIRST_COLUMNS, *coupler_columns)}
            write_wheels_csv(subset, tmp / "couplers3d.csv")
            files.append("couplers3d.csv")
        if plots:
            from trainsim3d.report.scene3d import export_glb, render_png

            scene = []
            if meshes:
                export_glb(meshes, tmp / "scene.glb")
                render_png(meshes, tmp / "scene.png", title=f"{metrics['scenario']}: end of run")
                scene = ["scene.glb", "scene.png"]
            pngs = plot_3d_histories(histories, tmp, title=metrics["scenario"])
            write_3d_report(metrics, pngs, tmp, scene_files=scene)
            files += [*scene, "report.html", *[p.name for p in pngs]]
        done = dict(metrics, outputs=files)
        (tmp / "metrics.json").write_text(json.dumps(done, indent=2, default=_json_default))

    return write_folder_atomically(out, write, option="output folder")


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return str(value)
