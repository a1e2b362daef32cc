"""Files of a mixed 1-D/3-D run: the 3-D files plus the window, criteria and 1-D overview.

``write_mixed_run`` writes, into a temporary sibling folder renamed into place when complete:
``wheels.csv`` and the 3-D history plots (:mod:`trainsim3d.report.run3d`), ``couplers_mixed.csv``
(the 1-D side's coupler forces during the mixed run), ``metric_yq.png`` (Y/Q of every wheel of
the window with the criteria's Y/Q limit lines), ``overview_1d.png`` (the 1-D pass's peak
tension and compression per coupler with the window marked, and the window's boundary coupler
forces in the 1-D pass and in the mixed run), ``metrics.json`` and ``report.html``.
"""

from __future__ import annotations

import html
import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from trainsim3d.longitudinal.kernel import EX_MAX_N, EX_MIN_N
from trainsim3d.metrics.wheel_rail import derailment_coefficient
from trainsim3d.metrics.wheels import wheel_columns
from trainsim3d.outputs import write_folder_atomically
from trainsim3d.report.run3d import (_json_default, _rows, plot_3d_histories,
                                     write_wheels_csv)


def _plot_yq(histories, metrics, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 4))
    t = histories["time_s"]
    places = metrics["window"]["vehicles"]
    for vehicle, wheelset, side in wheel_columns(histories):
        base = f"v{vehicle}_ws{wheelset}_{side}"
        dc = derailment_coefficient(histories[f"{base}_Y_kN"] * 1e3,
                                    histories[f"{base}_Q_kN"] * 1e3, side=side)
        ax.plot(t, dc, lw=0.7, label=f"car {places[vehicle - 1]} ws{wheelset} {side}")
    lines: dict[float, list[str]] = {}
    for c in metrics["criteria"]:
        if "derailment" in c["metric"]:
            lines.setdefault(float(c["limit"]), []).append(
                f"{c['name']} {c['metric'].replace('max_derailment_coefficient', 'Y/Q')} "
                f"({c['status']})")
    for limit, labels in lines.items():
        ax.axhline(limit, ls="--", color="k", lw=0.8)
        ax.annotate(f"{limit:g}: " + "; ".join(labels), (t[0], limit), fontsize=7,
                    va="bottom")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("Y/Q (raw)")
    ax.set_title("derailment coefficient of the 3-D window's wheels")
    ax.legend(fontsize=6, ncol=4)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _plot_overview(one_d, coupling, metrics, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    places = metrics["window"]["vehicles"]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 7))
    ex = one_d.extremes
    k = np.arange(1, ex.shape[1] + 1)
    a1.plot(k, ex[EX_MAX_N] / 1e3, label="peak tension")
    a1.plot(k, ex[EX_MIN_N] / 1e3, label="peak compression")
    a1.axvspan(places[0] - 1, places[-1], color="orange", alpha=0.3, label="3-D window")
    a1.set_xlabel("coupler (k joins vehicles k and k+1)")
    a1.set_ylabel("force (kN)")
    a1.set_title("1-D pass: peak coupler forces along the train")
    a1.legend(fontsize=8)
    for c, style in ((places[0] - 1, "C0"), (places[-1], "C1")):
        if 1 <= c <= ex.shape[1]:
            a2.plot(one_d.t_s, one_d.coupler_force_n[:, c - 1] / 1e3, color=style, lw=0.8,
                    ls="--", label=f"coupler {c}, 1-D pass")
            if coupling["time_s"].size:
                a2.plot(coupling["time_s"], coupling["coupler_force_n"][:, c - 1] / 1e3,
                        color=style, lw=1.2, label=f"coupler {c}, mixed run")
    a2.set_xlabel("time (s)")
    a2.set_ylabel("force (kN, tension +)")
    a2.set_title("the window's boundary couplers")
    a2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_mixed_report(metrics: Mapping, images, out: Path) -> Path:
    """``report.html``: scenario, window and why, criteria table, per-wheel maxima, plots."""
    w = metrics["window"]
    crit = _rows(["criterion", "metric", "limit", "value", "where", "pass", "limit status",
                  "source"],
                 [[c["name"], c["metric"], f"{c['limit']:g}",
                   "-" if c["value"] is None else f"{c['value']:.3f}", c["where"],
                   {True: "pass", False: "FAIL", None: "not judged"}[c["pass"]], c["status"],
                   c["source"]] for c in metrics["criteria"]])
    wheels = _rows(
        ["car", "wheelset", "side", "outer", "max Q (kN)", "max |Y| (kN)", "max Y/Q",
         "max Y/Q 2 m", "max unloading"],
        [[x["place"], x["wheelset"], x["side"], x["outer"], f"{x['max_Q_kN']:.1f}",
          f"{x['max_Y_kN']:.1f}", f"{x['max_derailment_coefficient']:.3f}",
          f"{x.get('max_derailment_coefficient_2m', float('nan')):.3f}",
          f"{x['max_unloading_rate']:.3f}"] for x in metrics["wheels"]])
    imgs = "".join(f'<p><img src="{html.escape(Path(p).name)}" style="max-width:100%"></p>'
                   for p in images)
    v = metrics["code_version"]
    page = f"""<html><head><meta charset="utf-8"><title>{html.escape(metrics['scenario'])}</title>
<style>body{{font-family:sans-serif;max-width:1100px}} td,th{{padding:2px 8px}}
table{{border-collapse:collapse}} tr:nth-child(even){{background:#f3f3f3}}</style></head><body>
<h1>{html.escape(metrics['scenario'])} (mixed 1-D/3-D)</h1>
<p>{html.escape(str(metrics.get('source', '')))}</p>
<h2>Window</h2>
<p>Vehicles {html.escape(str(w['vehicles']))} of {metrics['vehicles_1d']} in 3-D
({metrics['bodies']} bodies, {metrics['contacts']} wheel-rail contacts) from
{metrics['span_s'][0]:g} s to {metrics['span_s'][1]:g} s after a {metrics['settle_s']:g} s
settle. Why: {html.escape(w['reason'])}. Wall time {metrics['wall_s']:.1f} s.
Data: <a href="wheels.csv">wheels.csv</a>, <a href="couplers_mixed.csv">couplers_mixed.csv</a>,
<a href="metrics.json">metrics.json</a>.</p>
<h2>Criteria</h2>
<p>A limit marked <i>recalled</i> is the commonly quoted value, not checked against the
standard's text: its verdict is an engineering indication.</p>{crit}
<h2>Per-wheel maxima</h2>{wheels}
<h2>Plots</h2>{imgs}
<p style="color:#666">trainsim3d {html.escape(str(v['trainsim3d']))}, git
{html.escape(str(v['git']))}, exudyn {html.escape(str(v.get('exudyn', '?')))}.</p>
</body></html>
"""
    path = out / "report.html"
    path.write_text(page)
    return path


def write_mixed_run(out: Path, histories: Mapping[str, np.ndarray], metrics: dict, *, one_d,
                    coupling: Mapping[str, np.ndarray], window, meshes=None,
                    plots: bool = True) -> Path:
    """Write a mixed run's folder (module docstring); a failure leaves a previous folder."""
    out = Path(out).resolve()

    def write(tmp: Path) -> None:
        write_wheels_csv(histories, tmp / "wheels.csv")
        forces = coupling["coupler_force_n"]
        n = forces.shape[1] if forces.ndim == 2 else 0
        table = np.column_stack([coupling["time_s"], forces / 1e3]) if n else np.zeros((0, 1))
        np.savetxt(tmp / "couplers_mixed.csv", table, delimiter=",", fmt="%.6g",
                   header="time_s," + ",".join(f"c{k}_kN" for k in range(1, n + 1)),
                   comments="")
        files = ["wheels.csv", "couplers_mixed.csv", "metrics.json"]
        if plots:
            from trainsim3d.report.scene3d import export_glb, render_png

            images = [_plot_yq(histories, metrics, tmp / "metric_yq.png"),
                      _plot_overview(one_d, coupling, metrics, tmp / "overview_1d.png")]
            if meshes:
                export_glb(meshes, tmp / "scene.glb")
                images.append(render_png(meshes, tmp / "scene.png",
                                         title=f"{metrics['scenario']}: end of the window"))
                files.append("scene.glb")
            images += plot_3d_histories(histories, tmp, title=metrics["scenario"])
            write_mixed_report(metrics, images, tmp)
            files += ["report.html", *[Path(p).name for p in images]]
        written = dict(metrics, outputs=files)
        (tmp / "metrics.json").write_text(json.dumps(written, indent=2, default=_json_default))

    write_folder_atomically(out, write)
    return out
