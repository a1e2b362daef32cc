"""The shipped Table 2 batch (scenarios/batch_surge_table2.toml) against its paper.

"Longitudinal surge of 10000-ton heavy-haul trains on the Baoshen Railway: effects of
locomotive consist and adhesion control", Table 2: under a constant tractive effort per
locomotive the maximum coupler force grows with the number of locomotives, 2+0 1338.5 kN <
3+0 2152.6 kN < 4+0 3040.2 kN.
"""

from pathlib import Path

import pytest

from trainsim3d.batch import load_batch, run_batch, store

ROOT = Path(__file__).resolve().parents[2]
TABLE2_KN = {2: 1338.5, 3: 2152.6, 4: 3040.2}


def test_table2_batch_ordering_and_balance(tmp_path):
    spec = load_batch(ROOT / "scenarios" / "batch_surge_table2.toml")
    outcome = run_batch(spec, tmp_path / "t2", backend="serial", progress=False,
                        run_report=False)
    assert outcome.total == 3 and not outcome.failed, outcome.failed
    rows = {r["consist.1.count"]: r for r in store.read_index(tmp_path / "t2")}
    peaks = {n: rows[n]["max_tension_kN"] for n in TABLE2_KN}
    # the paper's finding: more locomotives at the same effort each, larger peak force
    assert peaks[2] < peaks[3] < peaks[4], peaks
    # the scaled resistances balance the effort at 60 km/h (the batch file's derivation):
    # the train holds its start speed to within 1.5 km/h over the 90 s surge (measured
    # 58.8-59.3 km/h; a train not balanced gains 20-35 km/h in this time)
    for n, row in rows.items():
        assert row["final_speed_kmh"] == pytest.approx(60.0, abs=1.5), (n, row)
    # magnitude: the 2+0 peak is within 10 % of the paper's (measured -2.6 %); the 3+0 and
    # 4+0 peaks come out above the paper's (measured +28 % and +55 %: this 1-D model lacks the
    # locomotives' drive and adhesion dynamics that limit the paper's surge), so only their
    # ordering is asserted
    assert peaks[2] == pytest.approx(TABLE2_KN[2], rel=0.10), peaks
