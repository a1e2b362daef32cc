"""Window choice: the mixed-model rule (Vehicle System Dynamics 54(11), 2016, section 5.3) on
constructed trains."""

from __future__ import annotations

import pytest

from trainsim3d.errors import InputError
from trainsim3d.window import WindowRule, select_window

LOCO, WAGON = "locomotive", "wagon"


def _train(kinds, peaks, times=None):
    return dict(vehicle_kinds=kinds, coupler_peak_n=peaks,
                coupler_peak_time_s=times or [10.0] * len(peaks), run_end_s=60.0)


def test_three_wagons_around_the_worst_coupler_far_from_locomotives():
    kinds = [LOCO] + [WAGON] * 9
    peaks = [100e3, 200e3, 300e3, 900e3, 800e3, 100e3, 50e3, 40e3, 30e3]
    w = select_window(WindowRule(), **_train(kinds, peaks))
    # coupler 4 joins vehicles 4 and 5; coupler 5 (behind vehicle 5) is the more loaded
    # neighbour, so vehicle 5 is the focus and 4-5-6 go 3-D, covering couplers 4 and 5
    assert w.focus_coupler == 4 and w.focus_vehicle == 5
    assert w.vehicles == (4, 5, 6)
    assert "900.0 kN" in w.reason
    assert (w.start_s, w.end_s) == (5.0, 35.0)


def test_locomotive_group_plus_adjacent_wagons():
    kinds = [LOCO] + [WAGON] * 4 + [LOCO, LOCO] + [WAGON] * 4
    peaks = [10e3] * 10
    peaks[5] = 1e6  # coupler 6 joins the two mid-train locomotives (places 6 and 7)
    w = select_window(WindowRule(), **_train(kinds, peaks))
    assert w.vehicles == (5, 6, 7, 8)
    assert "locomotive group 6-7" in w.reason
    # a head-end locomotive: its two adjacent wagons are both behind it
    head = select_window(WindowRule(), **_train([LOCO] + [WAGON] * 5, [9e5, 1e5, 1e5, 1e5, 1e5]))
    assert head.vehicles == (1, 2, 3)
    tail = select_window(WindowRule(), **_train([WAGON] * 5 + [LOCO], [1e5, 1e5, 1e5, 1e5, 9e5]))
    assert tail.vehicles == (4, 5, 6)


def test_named_vehicles_counts_clipping_and_bad_rules():
    kinds = [WAGON] * 5
    peaks = [1.0, 2.0, 3.0, 9.0]
    w = select_window(WindowRule(count=5), **_train(kinds, peaks))
    assert w.vehicles == (1, 2, 3, 4, 5)  # clipped to the train
    w = select_window(WindowRule(vehicles=(2, 3)), **_train(kinds, peaks))
    assert w.vehicles == (2, 3) and "named" in w.reason
    assert select_window(WindowRule(), **_train([WAGON], [])).vehicles == (1,)
    with pytest.raises(InputError, match="consecutive"):
        WindowRule(vehicles=(1, 3))
    with pytest.raises(InputError, match="vehicles 1 to 5"):
        select_window(WindowRule(vehicles=(5, 6)), **_train(kinds, peaks))
    with pytest.raises(InputError, match="force"):
        WindowRule(force="shear")
    with pytest.raises(InputError, match="start_s"):
        select_window(WindowRule(start_s=50.0, end_s=70.0), **_train(kinds, peaks))


def test_span_is_clipped_to_the_run():
    kinds = [WAGON] * 4
    w = select_window(WindowRule(lead_in_s=5.0, after_s=25.0),
                      **_train(kinds, [1.0, 5.0, 2.0], times=[1.0, 2.0, 58.0]))
    assert (w.start_s, w.end_s) == (0.0, 27.0)
