"""Criteria: the worst wheel is judged, unknown names and missing metrics are said."""

from __future__ import annotations

import pytest

from trainsim3d.errors import InputError
from trainsim3d.metrics.criteria import CRITERIA, evaluate


def _wheels():
    return [
        {"vehicle": 1, "wheelset": 1, "side": "left", "max_derailment_coefficient": 0.30,
         "max_derailment_coefficient_2m": 0.25, "max_unloading_rate": 0.10},
        {"vehicle": 1, "wheelset": 1, "side": "right", "max_derailment_coefficient": 0.85,
         "max_derailment_coefficient_2m": 0.62, "max_unloading_rate": 0.70},
    ]


def test_worst_wheel_judged_against_each_limit():
    verdicts = {(v.name, v.metric): v for v in evaluate(["EN14363", "GB/T5599-2019"],
                                                        _wheels())}
    en = verdicts[("EN14363", "max_derailment_coefficient_2m")]
    assert en.value == pytest.approx(0.62) and en.passed is True and en.where == "v1_ws1_right"
    gb = verdicts[("GB/T5599-2019", "max_derailment_coefficient")]
    assert gb.value == pytest.approx(0.85) and gb.passed is False
    assert verdicts[("GB/T5599-2019", "max_unloading_rate")].passed is False
    assert all(v.status in ("recalled", "confirmed") for v in verdicts.values())


def test_missing_metric_is_not_judged_and_unknown_name_refused():
    (aar,) = evaluate(["AAR-M1001-XI"], _wheels())
    assert aar.value is None and aar.passed is None
    with pytest.raises(InputError, match="did you mean 'EN14363'"):
        evaluate(["EN14636"], _wheels())
    assert set(CRITERIA) >= {"EN14363", "GB/T5599-2019", "AAR-M1001-XI", "49CFR213.333"}
