"""Adhesion zone against traction fault, and confounded causes (the diagnosis of issue 14).

Synthetic runs of the disclosed sample's 206-vehicle train (four locomotives ahead, two in
the middle) hide a zone of low adhesion (mu 0.15-0.25, 2-4 km) on the climb from km 20.3 or
on the level stretch from km 15.7 (where the log is notched up to 14 from a low speed): the
diagnosis must name ``adhesion_limit`` with mu within 0.03 and both edges within 1 km. A
traction fault of similar effect on the same climb must still be ``locomotive_fault``. A run
built to be ambiguous, a short train whose two locomotives (one traction group, the
instrumented coupler behind both) run in their constant-force range at notch 12 through the
zone, where one locomotive without traction and a cap of half the effort on each take the
same force off the train, must be reported as ambiguous with both causes and the evidence
that would separate them.

Tolerances: the record's noise (0.15 km/h, 4 kN) is far below the effects; mu is known to
0.03 (the issue's figure), and a zone edge only matters where the cap bites: the edges are
required within 1 km, and the hidden zones are placed where the cap bites over the whole zone
(the effort at the recorded speed is above mu m g there), so that both edges are identifiable.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from trainsim3d.units import kmh_to_mps
from trainsim3d.validation.compare import Residuals
from trainsim3d.validation.confounded import ranking_margin
from trainsim3d.validation.diagnose import diagnose
from trainsim3d.validation.package import load_measured_run
from trainsim3d.validation.registry import Extension
from trainsim3d.validation.synthetic import make_synthetic_run

SAMPLE = Path(__file__).resolve().parents[1] / "data" / "measured-runs" / "sample-offset"
DURATION_S = 500.0


def level_controls(base) -> dict:
    """The sample's log with every row before km 18.4 at notch 14 (a start from low speed
    on the level stretch km 15.70-18.46 with full traction)."""
    controls = {k: np.array(v, float) for k, v in base.controls.items() if k != "line"}
    before = controls["position_m"] < 18400.0
    controls["trac1_notch"][before] = 14.0
    controls["trac2_notch"][before] = 14.0
    return controls


# (name, hidden cause, parameters, start km, start km/h, seed, level?)
CASES = {
    "climb-0.20": ("adhesion_limit", {"adhesion_coefficient": 0.20, "from_km": 22.6,
                                      "to_km": 25.6}, 21.5, 48.0, 3, False),
    "climb-0.16": ("adhesion_limit", {"adhesion_coefficient": 0.16, "from_km": 23.0,
                                      "to_km": 25.0}, 21.5, 48.0, 13, False),
    "climb-0.24": ("adhesion_limit", {"adhesion_coefficient": 0.24, "from_km": 21.8,
                                      "to_km": 24.0}, 21.5, 30.0, 23, False),
    "level-0.15": ("adhesion_limit", {"adhesion_coefficient": 0.15, "from_km": 15.8,
                                      "to_km": 17.9}, 15.7, 10.0, 4, True),
    "level-0.16": ("adhesion_limit", {"adhesion_coefficient": 0.16, "from_km": 15.8,
                                      "to_km": 17.8}, 15.7, 10.0, 14, True),
    "fault-climb": ("locomotive_fault", {"vehicle": 2, "from_km": 22.6, "to_km": 25.0},
                    21.5, 48.0, 4, False),
}


def make_case(tmp_path: Path, name: str):
    cause, params, start_km, speed_kmh, seed, level = CASES[name]
    base = load_measured_run(SAMPLE)
    path = make_synthetic_run(base, tmp_path / name, hidden=[Extension(cause, params)],
                              seed=seed, duration_s=DURATION_S,
                              controls=level_controls(base) if level else None,
                              start_position_m=start_km * 1000.0,
                              start_speed_mps=kmh_to_mps(speed_kmh), name=name)
    return load_measured_run(path), cause, params


def check_case(tmp_path: Path, name: str):
    run, cause, true = make_case(tmp_path, name)
    d = diagnose(run)
    top = d.as_dict()["candidates"][:3]
    assert d.cause == cause, (name, true, top)
    assert not d.ambiguous, (name, d.explanation)
    if cause == "adhesion_limit":
        assert abs(d.parameters["adhesion_coefficient"] - true["adhesion_coefficient"]) <= 0.03
        assert abs(d.parameters["from_km"] - true["from_km"]) <= 1.0, d.parameters
        assert abs(d.parameters["to_km"] - true["to_km"]) <= 1.0, d.parameters
    else:  # the fault in the right traction group (vehicles 1-4 pull through coupler 4)
        assert d.parameters["vehicle"] in (1, 2, 3, 4), d.parameters
        assert abs(d.parameters["from_km"] - true["from_km"]) <= 0.4, d.parameters
    assert d.gain_pct >= 50.0
    return d


@pytest.mark.slow  # a whole diagnosis of a 206-vehicle run (50-90 s on 2 cores): in the slow
# suite with the other cases; the default suite keeps the locator, the ambiguous run and the
# synthetic adhesion case of test_diagnose_synthetic.py
def test_adhesion_zone_on_a_climb_is_named_with_its_coefficient_and_edges(tmp_path):
    d = check_case(tmp_path, "climb-0.20")
    # the fault, second, is reported with the margin by which it is behind
    assert d.runner_up and d.ranking_margin > 2.0 * d.margin_sigma, d.as_dict()["ranking"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["climb-0.16", "climb-0.24", "level-0.15", "level-0.16",
                                  "fault-climb"])
def test_adhesion_and_fault_more_cases(tmp_path, name):
    check_case(tmp_path, name)


def test_adhesion_locator_proposes_the_zone_and_coefficient(tmp_path):
    """The global locator alone (one nominal simulation): its best proposal is within the
    tolerances the whole diagnosis must meet."""
    from trainsim3d.validation.causes import linear_adhesion_zones
    from trainsim3d.validation.evaluate import Evaluator

    run, _, true = make_case(tmp_path, "climb-0.16")
    zones = linear_adhesion_zones(Evaluator(run))
    assert zones, "no zone proposed"
    _, mu, a, b = zones[0]
    assert abs(mu - true["adhesion_coefficient"]) <= 0.03, zones
    assert abs(a - true["from_km"]) <= 1.0 and abs(b - true["to_km"]) <= 1.0, zones


def make_ambiguous_run(tmp_path: Path):
    """Two locomotives (one traction group) and 60 wagons on the 1 in 120 climb at notch 12,
    25 km/h: below the corner speed (3 MW / 380 kN = 28 km/h) the effort is the notch's
    share of the maximum force, independent of the speed, so locomotive 1 without traction
    over km 21.6-22.0 takes off the train what a cap of half that effort on both does
    (mu = 12/14 * 380 kN / 2 / (126 t g) = 0.132); coupler A (2) sits behind both."""
    base = load_measured_run(SAMPLE)
    controls = {"position_m": np.array([20000.0]), "trac1_notch": np.array([12.0]),
                "trac2_notch": np.array([12.0]), "brake": np.array([0.0]),
                "speed_mps": np.array([0.0])}
    hidden = [Extension("locomotive_fault", {"vehicle": 1, "from_km": 21.6, "to_km": 22.0})]
    path = make_synthetic_run(base, tmp_path / "ambiguous", hidden=hidden, seed=5,
                              duration_s=400.0, consist=[("loco-7E1", 2, 1),
                                                         ("wagon-coalink", 60, 1)],
                              coupler_a=2, controls=controls, start_position_m=21200.0,
                              start_speed_mps=kmh_to_mps(25.0), name="ambiguous")
    return load_measured_run(path)


def test_a_run_built_to_be_ambiguous_is_reported_as_ambiguous(tmp_path):
    from trainsim3d.validation.report import write_report

    run = make_ambiguous_run(tmp_path)
    d = diagnose(run)
    data = d.as_dict()
    assert d.ambiguous, (d.explanation, data["candidates"][:3], data["ranking"])
    names = {c["cause"] for c in data["confounded_causes"]}
    assert names == {"adhesion_limit", "locomotive_fault"}, data["confounded_causes"]
    assert d.explanation.startswith("ambiguous:")
    assert data["ranking"]["margin"] < 2.0 * data["ranking"]["margin_sigma"]
    kinds = [e["kind"] for e in data["separating_evidence"]]
    assert {"second_coupler", "locomotive_effort", "effort_against_speed"} <= set(kinds)
    # the coupler that separates them is the one between the two locomotives: behind
    # locomotive 1 the force changes sign of its share when locomotive 1 loses traction
    coupler = next(e for e in data["separating_evidence"] if e["kind"] == "second_coupler")
    assert coupler["coupler"] == 1, coupler
    assert json.loads(json.dumps(data))["ambiguous"] is True
    report = write_report(run, d, tmp_path / "report").read_text()
    assert "ambiguous between" in report and "What would separate them" in report


class _NoiseEvaluator:
    """Stands in for an Evaluator: residuals of two models against a record of white noise,
    model B off by a constant speed bias (an independent check of the margin's
    uncertainty)."""

    def __init__(self, n: int, bias_kmh: float, seed: int):
        rng = np.random.default_rng(seed)
        t = np.arange(n, dtype=float)
        self.sigma = {"speed_kmh": 0.15, "coupler_A_kN": 4.0}
        self.speed = rng.normal(0.0, 0.15, n)
        self.force = rng.normal(0.0, 4.0, n)
        self.bias = bias_kmh
        self.block = np.floor(t / 30.0).astype(int)
        self.test_mask = self.block % 2 == 1
        self.t = t

    def residuals(self, extensions, fine=False):
        shift = self.bias if extensions == ("b",) else 0.0
        return Residuals(time_s=self.t, distance_km=self.t, speed_kmh=self.speed + shift,
                         coupler_a_kn=self.force)


def test_margin_uncertainty_matches_the_white_noise_formula():
    """For white noise of level s and a model off by a bias b, the per-sample difference of
    normalised squares is (2 n b + b^2) / s^2: its variance 4 b^2 / s^2 over N independent
    held-out samples gives sd(J_b - J_a) = 2 b / (s sqrt(N)), and the log margin's standard
    deviation is that over sqrt(J_a J_b) (J_a = 2, J_b = 2 + b^2 / s^2). The batch-means
    estimate from 30 s blocks must agree within the scatter of its own estimate (about
    1/sqrt(2 K) for K blocks: 13 % for 31 blocks; 3 standard errors allowed), averaged over
    seeds."""
    n, bias, s = 1860, 0.05, 0.15
    ratios = []
    for seed in range(6):
        ev = _NoiseEvaluator(n, bias, seed)
        m = ranking_margin(ev, ("a",), ("b",))
        n_test = int(ev.test_mask.sum())
        j_a, j_b = 2.0, 2.0 + (bias / s) ** 2
        expected = 2.0 * bias / (s * math.sqrt(n_test)) / math.sqrt(j_a * j_b)
        ratios.append(m["sigma"] / expected)
        assert m["blocks"] == 31
    assert abs(np.mean(ratios) - 1.0) < 3 * 0.13 / math.sqrt(len(ratios)), ratios
