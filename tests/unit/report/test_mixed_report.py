"""Files of a mixed run (trainsim3d.report.mixed_report) from constructed histories."""

from __future__ import annotations

import json
import re
from types import SimpleNamespace

import numpy as np

from trainsim3d.metrics.criteria import evaluate
from trainsim3d.metrics.wheels import wheel_maxima
from trainsim3d.report.mixed_report import write_mixed_run


def _inputs():
    t = np.linspace(0.0, 2.0, 201)
    h = {"time_s": 5.0 + t, "distance_m": 3000.0 + 16.0 * t}
    for v in (1, 2, 3):
        for ws in (1, 2, 3, 4):
            # the middle car's first wheelset: outer (right) wheel at Y/Q up to 0.9 (the
            # flange-climb sign of metrics.wheel_rail: +Y/Q on the right wheel)
            peak = 0.9 if (v, ws) == (2, 1) else 0.3
            h[f"v{v}_ws{ws}_right_Q_kN"] = np.full_like(t, 100.0)
            h[f"v{v}_ws{ws}_right_Y_kN"] = 100.0 * peak * np.sin(np.pi * t / 2.0)
            h[f"v{v}_ws{ws}_left_Q_kN"] = np.full_like(t, 120.0)
            h[f"v{v}_ws{ws}_left_Y_kN"] = np.full_like(t, -10.0)
    wheels = wheel_maxima(h, distance_m=h["distance_m"], outer_side="right")
    for w in wheels:
        w["place"] = 29 + w["vehicle"]
    verdicts = evaluate(("EN14363", "GB/T5599-2019"), wheels)
    metrics = {
        "scenario": "constructed", "source": "test", "vehicles_1d": 40,
        "window": {"vehicles": [30, 31, 32], "reason": "vehicles 30-32 named by the scenario"},
        "span_s": [5.0, 7.0], "bodies": 33, "contacts": 24, "settle_s": 1.0, "wall_s": 1.0,
        "wheels": wheels,
        "criteria": [{"name": v.name, "metric": v.metric, "source": v.source,
                      "status": v.status, "limit": v.limit, "value": v.value, "where": v.where,
                      "pass": v.passed} for v in verdicts],
        "code_version": {"trainsim3d": "x", "git": "y", "exudyn": "z", "python": "3"},
    }
    n = 40
    extremes = np.zeros((6, n - 1))
    extremes[0] = 100e3
    extremes[3] = -200e3
    one_d = SimpleNamespace(extremes=extremes, t_s=np.linspace(0, 10, 11),
                            coupler_force_n=np.full((11, n - 1), -50e3))
    coupling = {"time_s": np.linspace(5, 7, 21), "coupler_force_n": np.full((21, n - 1), -60e3),
                "speed_mps": np.full((21, n), 16.0)}
    return h, metrics, one_d, coupling


def test_mixed_run_folder(tmp_path):
    h, metrics, one_d, coupling = _inputs()
    out = write_mixed_run(tmp_path / "run", h, metrics, one_d=one_d, coupling=coupling,
                          window=None, meshes=None, plots=True)
    saved = json.loads((out / "metrics.json").read_text())
    assert saved["window"]["vehicles"] == [30, 31, 32]
    by_metric = {(c["name"], c["metric"]): c for c in saved["criteria"]}
    # the raw peak Y/Q 0.9 of car 31's outer wheel fails GB/T 5599's 0.8 raw-peak limit
    gb = by_metric[("GB/T5599-2019", "max_derailment_coefficient")]
    assert gb["pass"] is False and abs(gb["value"] - 0.9) < 1e-3 and gb["limit"] == 0.8
    page = (out / "report.html").read_text()
    assert "named by the scenario" in page and "FAIL" in page and "recalled" in page
    for name in ("metric_yq.png", "overview_1d.png", "wheels.csv", "couplers_mixed.csv"):
        assert (out / name).stat().st_size > 0
    table = np.loadtxt(out / "couplers_mixed.csv", delimiter=",", skiprows=1)
    assert table.shape == (21, 40) and np.allclose(table[:, 1:], -60.0)


def test_mixed_run_report_renders_in_headless_chromium(tmp_path, chromium_screenshot):
    h, metrics, one_d, coupling = _inputs()
    out = write_mixed_run(tmp_path / "run", h, metrics, one_d=one_d, coupling=coupling,
                          window=None, meshes=None, plots=True)
    page = (out / "report.html").read_text()
    images = re.findall(r'<img[^>]+src="([^"]+)"', page)
    # every picture the page names is in the run folder (a broken link renders as an icon)
    assert images and all((out / src).is_file() for src in images), images
    image, colours = chromium_screenshot(out / "report.html", "mixed_run_report")
    # the page drew its plots: hundreds of distinct colours (anti-aliased lines and text);
    # a blank page, or one whose images failed to load, has a handful
    assert image.shape[0] >= 1000
    assert colours > 200, colours
