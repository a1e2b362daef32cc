"""The batch report: files, links, plots, and a render in headless Chromium."""

from __future__ import annotations

from trainsim3d.batch import load_batch
from trainsim3d.cli import main

from .helpers import ROOT


def test_every_shipped_batch_file_expands_and_every_run_loads():
    from trainsim3d.scenario import load_scenario

    files = [p for p in sorted((ROOT / "scenarios").glob("*.toml"))
             if "\n[batch]" in "\n" + p.read_text()]
    assert {"batch_smoke.toml", "batch_curving_traction_ratio.toml",
            "batch_c70_derailment_statistics.toml"} <= {p.name for p in files}
    fidelities = set()
    for path in files:
        spec = load_batch(path)
        runs = spec.runs()
        assert runs and len({r.run_id for r in runs}) == len(runs), path
        fidelities.add(spec.fidelity)
        # the scenario loader accepts the first and the last run (keys, route length, fidelity)
        for run in (runs[0], runs[-1]):
            assert load_scenario(spec.scenario_path, overrides=run.overrides).fidelity \
                == spec.fidelity, path
    assert fidelities == {"1d", "3d", "mixed"}


def test_smoke_batch_report_renders_in_headless_chromium(tmp_path, chromium_screenshot):
    out = tmp_path / "smoke"
    assert main(["batch", str(ROOT / "scenarios" / "batch_smoke.toml"), "-o", str(out),
                 "--backend", "serial", "--no-progress"]) == 0
    assert main(["report", str(out)]) == 0
    page = (out / "report.html").read_text()
    assert page.count('href="runs/') == 8
    for link in __import__("re").findall(r'href="(runs/[0-9a-f]+/report\.html)"', page):
        assert (out / link).is_file()
    pngs = sorted((out / "plots").glob("*.png"))
    # 6 scalar metrics x 2 varied parameters
    assert len(pngs) == 12 and all(f'src="plots/{p.name}"' in page for p in pngs)
    image, colours = chromium_screenshot(out / "report.html", "batch_smoke_report")
    # the page drew its images: many distinct colours, not a blank or error page
    assert image.shape[0] >= 1000
    assert colours > 200, colours
