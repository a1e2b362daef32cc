"""HTML report of a scenario batch: the parameter table with links to each run's report, a PNG
of each scalar metric against each varied parameter (one line per value of another varied
parameter with few values), the criteria's limit lines, and the exceedance statistics with
their convergence. It reads plain data (the batch description, index rows, statistics) and
writes files; it does not run anything."""

from __future__ import annotations

import html
import math
from pathlib import Path

MAX_LINES = 6  # a second varied parameter with at most this many values gives one line each
BASE = ("run_id", "status", "error", "code_version", "current")


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and \
        math.isfinite(float(value))


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in text).strip("_")


def _fmt(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _table(header: list[str], rows: list[list[str]]) -> str:
    """Header cells are escaped here; row cells must already be HTML."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def metric_columns(rows: list[dict], varied: list[str]) -> list[str]:
    """Scalar metric columns: numeric, not a varied key, not run_id/status/error."""
    names: list[str] = []
    for row in rows:
        names += [k for k in row if k not in names and k not in BASE and k not in varied]
    return [k for k in names if any(_is_number(r.get(k)) for r in rows)]


def flag_columns(rows: list[dict], varied: list[str]) -> list[str]:
    """True/False columns (criteria verdicts ``pass.<name>``, ``wheel_lifted``): shown in the
    runs table, not plotted."""
    names: list[str] = []
    for row in rows:
        names += [k for k in row if k not in names and k not in BASE and k not in varied]
    return [k for k in names if any(isinstance(r.get(k), bool) for r in rows)
            and all(r.get(k) is None or isinstance(r.get(k), bool) for r in rows)]


def _flag(value) -> str:
    return "" if not isinstance(value, bool) else ("yes" if value else "no")


def run_report_link(out: Path, run_id: str) -> str | None:
    """The run's own report relative to *out*: ``runs/<id>/report.html`` (1-D runs) or
    ``runs/<id>/run/report.html`` (runs with 3-D vehicles), None if it has none."""
    for rel in (f"runs/{run_id}/report.html", f"runs/{run_id}/run/report.html"):
        if (out / rel).is_file():
            return rel
    return None


def _x_positions(values: list) -> tuple[list[float], list[str] | None]:
    if all(_is_number(v) for v in values):
        return [float(v) for v in values], None
    labels = sorted({str(v) for v in values})
    return [float(labels.index(str(v))) for v in values], labels


def plot_metric(rows: list[dict], metric: str, *, x_key: str, group_key: str | None,
                limits: list[dict], path: Path) -> Path:
    """One PNG: *metric* of the finished runs against *x_key*, a line per *group_key* value
    (points only when the x values repeat within a line, e.g. random samples)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = [r for r in rows if r.get("status") == "done" and _is_number(r.get(metric))
            and r.get(x_key) is not None]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    groups: dict = {}
    for row in done:
        groups.setdefault(row.get(group_key) if group_key else None, []).append(row)
    all_x, labels = _x_positions([r[x_key] for r in done]) if done else ([], None)
    x_of = {id(r): x for r, x in zip(done, all_x)}
    for value, members in sorted(groups.items(), key=lambda kv: (not _is_number(kv[0]),
                                                                  kv[0] if _is_number(kv[0])
                                                                  else 0, str(kv[0]))):
        members.sort(key=lambda r: x_of[id(r)])
        xs = [x_of[id(r)] for r in members]
        ys = [float(r[metric]) for r in members]
        label = f"{group_key} = {_fmt(value)}" if group_key else None
        style = "o" if len(set(xs)) < len(xs) else "o-"
        ax.plot(xs, ys, style, ms=4, label=label)
    for limit in limits:
        if limit["metric"] == metric:
            ax.axhline(limit["value"], color="red", ls="--",
                       label=f"limit {limit['value']:g} ({limit['direction']})")
    if labels:
        ax.set_xticks(range(len(labels)), labels)
    ax.set_xlabel(x_key)
    ax.set_ylabel(metric)
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_convergence(estimate: dict, path: Path) -> Path:
    """Exceedance estimate and its interval against the number of runs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    conv = [c for c in estimate["convergence"] if c["n"] > 0]
    n = [c["n"] for c in conv]
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.fill_between(n, [c["lower"] for c in conv], [c["upper"] for c in conv], alpha=0.3,
                    label=f"{estimate['exceedance']['confidence']:.0%} Clopper-Pearson")
    ax.plot(n, [c["probability"] for c in conv], "k-", label="estimate k/n")
    ax.set_xlabel("runs n")
    ax.set_ylabel(f"P({estimate['metric']} {'>' if estimate['direction'] == 'above' else '<'} "
                  f"{estimate['limit']:g})")
    ax.set_ylim(0, 1)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _group_key(rows: list[dict], varied: list[str], x_key: str) -> str | None:
    for key in varied:
        if key != x_key and 1 < len({str(r.get(key)) for r in rows}) <= MAX_LINES:
            return key
    return None


def write_batch_report(outdir: str | Path, *, batch: dict, rows: list[dict],
                       statistics: list | None = None) -> Path:
    """Write ``OUTDIR/report.html`` and its PNGs under ``OUTDIR/plots/``; return the path."""
    out = Path(outdir)
    plots_dir = out / "plots"
    plots_dir.mkdir(exist_ok=True)
    varied = [k for k in batch.get("varied_keys", []) if any(k in r for r in rows)]
    metrics = metric_columns(rows, varied)
    flags = flag_columns(rows, varied)
    limits = batch.get("limits", [])
    images = []
    for metric in metrics:
        for x_key in varied:
            name = f"{_slug(metric)}__vs__{_slug(x_key)}.png"
            plot_metric(rows, metric, x_key=x_key, group_key=_group_key(rows, varied, x_key),
                        limits=limits, path=plots_dir / name)
            images.append((metric, x_key, f"plots/{name}"))
    n_done = sum(1 for r in rows if r.get("status") == "done")
    failed = [r for r in rows if r.get("status") != "done"]
    ordered = sorted(rows, key=lambda r: [_fmt(r.get(k)) if not _is_number(r.get(k))
                                          else f"{float(r[k]):020.6f}" for k in varied])
    param_rows = []
    for r in ordered:
        rel = run_report_link(out, r["run_id"])
        link = (f'<a href="{html.escape(rel)}">{html.escape(r["run_id"])}</a>' if rel
                else html.escape(r["run_id"]))
        param_rows.append([link, html.escape(r.get("status", ""))]
                          + [html.escape(_fmt(r.get(k))) for k in varied + metrics]
                          + [html.escape(_flag(r.get(k))) for k in flags]
                          + [html.escape(r.get("error") or "")])
    stats_html = ""
    if statistics:
        stat_rows = []
        for i, est in enumerate(statistics):
            e, d = est["exceedance"], est["distribution"]
            png = plot_convergence(est, plots_dir / f"convergence_{i}_{_slug(est['metric'])}.png")
            images.append((est["metric"], "runs (convergence)", f"plots/{png.name}"))
            stat_rows.append([html.escape(x) for x in (
                est["metric"], f"{'>' if est['direction'] == 'above' else '<'} {est['limit']:g}",
                f"{e['k']} / {e['n']}", _fmt(e["probability"]),
                f"[{e['lower']:.4f}, {e['upper']:.4f}] ({e['confidence']:.0%})",
                _fmt(d.get("mean")), _fmt(d.get("std")), _fmt(d.get("p95")), _fmt(d.get("max")),
                str(est["failed_runs_excluded"]), est.get("source", ""))])
        stats_html = "<h2>Exceedance of the limits</h2>" + _table(
            ["metric", "limit", "exceeded k / n", "estimate", "exact interval", "mean", "std",
             "95 % quantile", "max", "failed runs (excluded)", "source"], stat_rows)
    limit_html = _table(["metric", "limit", "exceeded when", "source"],
                        [[html.escape(x) for x in (lim["metric"], f"{lim['value']:g}",
                                                   lim["direction"], lim.get("source", ""))]
                         for lim in limits]) if limits else "<p>No limits declared.</p>"
    figures = "".join(f'<figure><img src="{html.escape(src)}" alt="{html.escape(m)} vs '
                      f'{html.escape(x)}"><figcaption>{html.escape(m)} against '
                      f"{html.escape(x)}</figcaption></figure>" for m, x, src in images)
    verdict_note = ("<p>pass.&lt;criterion&gt;: every limit of that criterion judged on the "
                    "run's 3-D wheels holds (yes) or one is exceeded (no); empty: none could "
                    "be judged. Limits marked recalled in the table above are indications, "
                    "not certifications.</p>" if any(f.startswith("pass.") for f in flags)
                    else "")
    title = html.escape(batch.get("name", "batch"))
    page = f"""<html><head><meta charset="utf-8"><title>{title}</title>
<style>body{{font-family:sans-serif;max-width:1300px}} td,th{{padding:2px 6px;font-size:12px}}
table{{border-collapse:collapse}} tr:nth-child(even){{background:#f3f3f3}}
figure{{display:inline-block;margin:4px}} img{{max-width:600px}}</style></head><body>
<h1>{title}</h1>
<p>{html.escape(batch.get("description", ""))}</p>
<p>Batch file {html.escape(str(batch.get("batch_file", "")))}; base scenario
{html.escape(str(batch.get("scenario", "")))}; fidelity {html.escape(batch.get("fidelity", ""))};
code {html.escape(str(batch.get("code_version", "")))}.</p>
<p><b>{len(rows)} runs: {n_done} done, {len(failed)} failed.</b></p>
<h2>Limits</h2>{limit_html}
{stats_html}
<h2>Plots</h2>{figures or "<p>No varied parameter or no finished run to plot.</p>"}
<h2>Runs</h2>{verdict_note}{_table(["run", "status", *varied, *metrics, *flags, "error"],
                                  param_rows)}
</body></html>
"""
    path = out / "report.html"
    path.write_text(page)
    return path
