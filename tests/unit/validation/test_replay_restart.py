"""Zone causes restart from the nominal replay's saved states: the same replay as from t = 0."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trainsim3d.validation.package import load_measured_run
from trainsim3d.validation.registry import Extension
from trainsim3d.validation.replay import replay

SAMPLE = Path(__file__).resolve().parents[2] / "data" / "measured-runs" / "sample-offset"
CHANNELS = ("time_s", "distance_km", "speed_kmh", "coupler_a_kn", "brake_fraction",
            "locomotive_force_n", "locomotive_km")
DT_S = 0.02  # the fitting step's order of magnitude (a coarse step keeps the test short)
UNTIL_S = 900.0


def test_zone_causes_restart_from_the_nominal_run_and_give_its_numbers_bit_for_bit():
    # the sample runs from km 12 (to km 26 in its first 900 s); a fault zone from km 18 and
    # an adhesion zone from km 20 act only once a locomotive reaches them, so their replays
    # start from a state of the nominal replay saved before then; the same kernel on the
    # same state: no tolerance
    run = load_measured_run(SAMPLE)
    nominal = replay(run, (), dt_s=DT_S, until_s=UNTIL_S, keep_checkpoints=True)
    assert nominal.restart_base is not None
    for ext, zone_km in ((Extension("locomotive_fault", {"vehicle": 1, "from_km": 18.0,
                                                          "to_km": 19.0}), 18.0),
                         (Extension("adhesion_limit", {"adhesion_coefficient": 0.12,
                                                        "from_km": 20.0, "to_km": 23.0}), 20.0)):
        full = replay(run, (ext,), dt_s=DT_S, until_s=UNTIL_S)
        again = replay(run, (ext,), dt_s=DT_S, until_s=UNTIL_S, restart_from=(nominal,))
        assert full.restarted_at_s == 0.0
        # restarted well into the run, before the lead locomotive reached the zone
        assert again.restarted_at_s > 0.3 * UNTIL_S
        lead_km = np.interp(again.restarted_at_s, nominal.time_s, nominal.distance_km)
        assert lead_km < zone_km
        for name in CHANNELS:
            assert np.array_equal(getattr(full, name), getattr(again, name)), (ext.cause, name)
        assert not np.array_equal(full.speed_kmh, nominal.speed_kmh)  # the zone acted


def test_causes_acting_from_the_start_do_not_restart():
    run = load_measured_run(SAMPLE)
    nominal = replay(run, (), dt_s=DT_S, until_s=300.0, keep_checkpoints=True)
    for ext in (Extension("running_resistance", {"resistance_scale": 1.2}),
                Extension("input_offset", {"offset_km": 0.5}),
                # a zone the lead locomotive starts in (the run starts at km 12.0)
                Extension("locomotive_fault", {"vehicle": 1, "from_km": 11.5, "to_km": 13.0})):
        again = replay(run, (ext,), dt_s=DT_S, until_s=300.0, restart_from=(nominal,))
        assert again.restarted_at_s == 0.0, ext.cause
    # and another end time or step is not restarted from either
    ext = Extension("locomotive_fault", {"vehicle": 1, "from_km": 14.0, "to_km": 15.0})
    assert replay(run, (ext,), dt_s=DT_S, until_s=300.0,
                  restart_from=(nominal,)).restarted_at_s > 0.0
    assert replay(run, (ext,), dt_s=DT_S, until_s=200.0,
                  restart_from=(nominal,)).restarted_at_s == 0.0
    assert replay(run, (ext,), dt_s=DT_S / 2, until_s=300.0,
                  restart_from=(nominal,)).restarted_at_s == 0.0
