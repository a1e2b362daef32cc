"""3-D run files from constructed histories: wheels.csv layout, plots, report, outer rail."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.metrics.wheels import wheel_maxima
from trainsim3d.report.run3d import plot_3d_histories, write_3d_report, write_wheels_csv
from trainsim3d.run3d import outer_side


def _histories(n=50):
    t = np.linspace(0.0, 1.0, n)
    h = {"time_s": t, "distance_m": 300.0 + 16.7 * t, "v1_speed_kmh": np.full(n, 60.0)}
    for w in (1, 2):
        h[f"v1_ws{w}_left_Q_kN"] = np.full(n, 110.0) - 10 * t
        h[f"v1_ws{w}_right_Q_kN"] = np.full(n, 130.0) + 10 * t
        h[f"v1_ws{w}_left_Y_kN"] = np.full(n, -20.0)
        h[f"v1_ws{w}_right_Y_kN"] = np.full(n, 55.0) * t
        h[f"v1_ws{w}_y_mm"] = -5.0 * t
        h[f"v1_ws{w}_yaw_mrad"] = 1.0 * t
    return h


def test_outer_side_from_curvature():
    assert outer_side([0.0, 1 / 500, 1 / 500]) == "right"   # left curve: outer rail right
    assert outer_side([0.0, -1 / 300]) == "left"
    assert outer_side([0.0, 1e-5]) is None                  # R 100 km: tangent
    assert outer_side([1 / 300, -1 / 300]) is None          # S-curve: no single outer rail


def test_wheels_csv_columns_and_values(tmp_path):
    h = _histories()
    path = write_wheels_csv(h, tmp_path / "wheels.csv")
    with path.open() as f:
        rows = list(csv.reader(f))
    assert rows[0][:2] == ["time_s", "distance_m"]
    assert set(rows[0]) == set(h)
    col = rows[0].index("v1_ws2_right_Y_kN")
    values = np.array([float(r[col]) for r in rows[1:]])
    # 9 significant digits: relative error below 1e-8
    assert np.allclose(values, h["v1_ws2_right_Y_kN"], rtol=1e-8, atol=1e-12)
    bad = dict(h, v1_ws1_y_mm=np.zeros(3))
    with pytest.raises(InputError, match="'v1_ws1_y_mm' has 3 samples"):
        write_wheels_csv(bad, tmp_path / "x.csv")


def test_plots_and_report(tmp_path):
    h = _histories()
    pngs = plot_3d_histories(h, tmp_path, title="t")
    names = {p.name for p in pngs}
    assert {"wheels_Q.png", "wheels_Y.png", "wheels_YQ.png", "wheelsets_y.png",
            "speeds.png"} <= names
    metrics = {"scenario": "t", "vehicles": 1, "bodies": 11, "contacts": 8, "duration_s": 1.0,
               "settle_s": 1.0, "wall_s": 2.0, "outer_side": "right",
               "wheels": wheel_maxima(h, distance_m=h["distance_m"], outer_side="right"),
               "settings": {"step_s": 5e-4},
               "code_version": {"trainsim3d": "0", "git": "x", "python": "3"}}
    page = write_3d_report(metrics, pngs, tmp_path, scene_files=["scene.glb", "scene.png"])
    text = page.read_text()
    for name in names | {"wheels.csv", "metrics.json", "scene.glb"}:
        assert name in text
    right = [w for w in metrics["wheels"] if w["side"] == "right"]
    assert all(w["outer"] for w in right)
    assert right[0]["max_derailment_coefficient"] == pytest.approx(55.0 / 140.0)


def test_run_folder_is_written_aside_and_renamed(tmp_path):
    """The folder appears whole under its name; an old one is replaced; a failure leaves the
    old one as it was and no temporary folder behind."""
    from trainsim3d.report.run3d import write_3d_run

    h = _histories()
    out = tmp_path / "run"
    out.mkdir()
    (out / "old.txt").write_text("previous run")
    metrics = {"scenario": "t", "wheels": wheel_maxima(h)}
    write_3d_run(out, h, metrics, plots=False)
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "wheels.csv"]
    assert [p.name for p in tmp_path.iterdir()] == ["run"]
    bad = dict(h, v1_ws1_y_mm=np.zeros(2))
    with pytest.raises(InputError):
        write_3d_run(out, bad, metrics, plots=False)
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "wheels.csv"]
    assert [p.name for p in tmp_path.iterdir()] == ["run"]
