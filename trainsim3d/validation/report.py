"""Writing a diagnosis: simulation CSVs, ``diagnosis.json``, plots and an HTML report."""

from __future__ import annotations

import html
import json
from pathlib import Path

from trainsim3d.validation.compare import record_channels
from trainsim3d.validation.diagnose import Diagnosis
from trainsim3d.validation.package import MeasuredRun
from trainsim3d.validation.registry import describe


def _figure(nrows: int):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, 1, figsize=(10, 3.2 * nrows), sharex=True, squeeze=False)
    return plt, fig, axes[:, 0]


def plot_series(run: MeasuredRun, diagnosis: Diagnosis, path: Path, *, against: str) -> None:
    """Record, nominal and extended simulation of speed and coupler_A force over time
    (``against="time"``) or position (``"position"``)."""
    rec = record_channels(run)
    base, ext = diagnosis.baseline_sim, diagnosis.extended_sim
    n = len(base.time_s)
    x = rec["time_s"][:n] if against == "time" else rec["distance_km"][:n]
    plt, fig, axes = _figure(2)
    for ax, key, sim_key, unit in ((axes[0], "speed_kmh", "speed_kmh", "speed (km/h)"),
                                   (axes[1], "coupler_A_kN", "coupler_a_kn",
                                    f"coupler {run.coupler_a} force (kN)")):
        ax.plot(x, rec[key][:n], color="0.4", lw=0.8, label="record")
        ax.plot(x, getattr(base, sim_key), color="tab:red", lw=0.9, label="nominal")
        if diagnosis.cause != "none":
            ax.plot(x, getattr(ext, sim_key), color="tab:blue", lw=0.9,
                    label=f"extended ({diagnosis.cause})")
        ax.set_ylabel(unit)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time (s)" if against == "time" else "lead vehicle position (km)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_residuals(run: MeasuredRun, diagnosis: Diagnosis, path: Path) -> None:
    """Residuals (record - simulation) before and after the extension, over time."""
    rec = record_channels(run)
    base, ext = diagnosis.baseline_sim, diagnosis.extended_sim
    n = len(base.time_s)
    t = rec["time_s"][:n]
    plt, fig, axes = _figure(2)
    for ax, key, sim_key, unit in ((axes[0], "speed_kmh", "speed_kmh", "speed residual (km/h)"),
                                   (axes[1], "coupler_A_kN", "coupler_a_kn",
                                    "coupler_A residual (kN)")):
        ax.plot(t, rec[key][:n] - getattr(base, sim_key), color="tab:red", lw=0.8,
                label="before (nominal)")
        ax.plot(t, rec[key][:n] - getattr(ext, sim_key), color="tab:blue", lw=0.8,
                label="after (extended)")
        ax.axhline(0.0, color="0.3", lw=0.5)
        ax.set_ylabel(unit)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_objective(diagnosis: Diagnosis, path: Path) -> bool:
    """Objective curve (fitting part) of the best candidate's first fitted parameter."""
    if not diagnosis.candidates:
        return False
    fit = diagnosis.candidates[0].fit
    curve = fit.curve
    if not curve or not curve.get("values"):
        return False
    plt, fig, axes = _figure(1)
    ax = axes[0]
    ax.semilogy(curve["values"], curve["objective"], "o-", ms=3, color="tab:blue")
    ax.axvline(fit.parameters[curve["parameter"]], color="tab:green", lw=0.8,
               label="fitted")
    ax.set_xlabel(f"{fit.cause}: {curve['parameter']}")
    ax.set_ylabel("normalised squared residual (fitting part)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True


def _table(rows: list[list], header: list[str]) -> str:
    out = ["<table border=1 cellspacing=0 cellpadding=3><tr>"
           + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>"]
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>")
    return "\n".join(out) + "</table>"


def _cause_html(data: dict) -> str:
    """The cause paragraph: one cause with its margin over the runner-up, or, when two are
    confounded, both, the margin with its standard deviation and the separating evidence."""
    r = data["ranking"]
    if not data["ambiguous"]:
        text = (f"<p><b>Cause: {html.escape(data['cause'])}</b>: "
                f"{html.escape(describe(data['cause'], data['parameters']))}.</p>")
        if r["runner_up"] and r["margin"] is not None:
            sigma = f" &plusmn; {r['margin_sigma']:.3f}" if r["margin_sigma"] is not None else ""
            text += (f"<p>Ahead of {html.escape(r['runner_up'])} by a held-out margin of "
                     f"{r['margin']:.3f}{sigma}.</p>")
        return text
    names = " and ".join(html.escape(c["cause"]) for c in data["confounded_causes"])
    items = "".join(f"<li><b>{html.escape(c['cause'])}</b>: {html.escape(c['explanation'])} "
                    f"(held-out gain {c['test_gain_pct']:.1f} %, criterion "
                    f"{c['criterion']:.3f})</li>" for c in data["confounded_causes"])
    evidence = "".join(f"<li>{html.escape(e['text'])}</li>"
                       for e in data["separating_evidence"])
    return (f"<p><b>Cause: ambiguous between {names}</b>: both explain the record about "
            f"equally well on the held-out part.</p><ul>{items}</ul>"
            f"<p>Ranking margin {r['margin']:.3f} &plusmn; {r['margin_sigma']:.3f} (one "
            f"standard deviation: {html.escape(r['uncertainty'])}); confounded below "
            f"{data['criterion']['ambiguity_sigmas']:g} standard deviations.</p>"
            f"<p>What would separate them:</p><ul>{evidence}</ul>")


def write_report(run: MeasuredRun, diagnosis: Diagnosis, out_dir: str | Path) -> Path:
    """Write ``baseline.csv``, ``extended.csv``, ``diagnosis.json``, the plots and
    ``report.html`` into *out_dir*; return the report's path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    diagnosis.baseline_sim.write_csv(out / "baseline.csv")
    diagnosis.extended_sim.write_csv(out / "extended.csv")
    data = diagnosis.as_dict()
    (out / "diagnosis.json").write_text(json.dumps(data, indent=1))
    plot_series(run, diagnosis, out / "time.png", against="time")
    plot_series(run, diagnosis, out / "position.png", against="position")
    plot_residuals(run, diagnosis, out / "residuals.png")
    has_curve = plot_objective(diagnosis, out / "objective.png")
    cand_rows = [[c["cause"], ", ".join(f"{k}={v:.4g}" for k, v in c["parameters"].items()),
                  f"{c['test_objective']:.3g}", f"{c['test_gain_pct']:.1f}",
                  f"{c['criterion']:.3f}", c["simulations"]] for c in data["candidates"]]
    err_rows = [["nominal", f"{data['baseline']['speed_rmse_kmh']:.3f}",
                 f"{data['baseline']['coupler_A_rmse_kN']:.1f}"],
                ["extended", f"{data['extended']['speed_rmse_kmh']:.3f}",
                 f"{data['extended']['coupler_A_rmse_kN']:.1f}"]]
    conc_rows = [[f"{c['km_from']:.1f}-{c['km_to']:.1f}", f"{100 * c['share']:.0f} %",
                  f"{c['speed_rmse_kmh']:.2f}", f"{c['coupler_A_rmse_kN']:.1f}"]
                 for c in data["baseline_concentration"]]
    notes = "".join(f"<li>{html.escape(n)}</li>" for n in data["residual_notes"]) or \
        "<li>none</li>"
    body = f"""<html><head><meta charset="utf-8"><title>Diagnosis of {html.escape(run.name)}</title>
</head><body>
<h1>Diagnosis of measured run {html.escape(run.name)}</h1>
{_cause_html(data)}
<p>Gain: {data['gain_pct']:.1f} % (noise-normalised RMS error of speed and coupler_A force);
{data['simulations']} simulations, {data['wall_s']:.1f} s.</p>
{_table(err_rows, ['model', 'speed RMSE (km/h)', 'coupler_A RMSE (kN)'])}
<h2>Residual notes</h2><ul>{notes}</ul>
<h2>Candidates (fitted on alternate blocks, scored on the others)</h2>
{_table(cand_rows, ['cause', 'parameters', 'held-out J', 'held-out gain %', 'criterion',
                    'simulations'])}
<p>Noise estimated from the record: speed {data['noise_sigma']['speed_kmh']:.3f} km/h,
coupler_A {data['noise_sigma']['coupler_A_kN']:.2f} kN. Control-log offset reconciled from the
common speed information: {data['offset_estimate_km']:+.3f} km.</p>
<h2>Where the nominal residuals concentrate</h2>
{_table(conc_rows, ['km', 'share of squared residual', 'speed RMSE (km/h)',
                    'coupler_A RMSE (kN)'])}
<h2>Record, nominal and extended simulations</h2>
<img src="time.png"><br><img src="position.png">
<h2>Residuals before and after</h2><img src="residuals.png">
{'<h2>Objective of the fitted parameter</h2><img src="objective.png">' if has_curve else ''}
</body></html>
"""
    path = out / "report.html"
    path.write_text(body)
    return path
