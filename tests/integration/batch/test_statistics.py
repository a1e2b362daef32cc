"""A statistics batch of real 1-D runs: the stopping rule and the report's statistics."""

from __future__ import annotations


from trainsim3d.batch import load_batch, run_batch, store
from trainsim3d.cli import main

from .helpers import SCENARIO


def _file(tmp_path, *, target: float, budget: int):
    path = tmp_path / f"stats_{target}.toml"
    path.write_text(f"""[meta]
name = "statistics"
[batch]
scenario = "{SCENARIO}"
[fixed]
"scenario.duration_s" = 2.0
[sample]
count = {budget}
seed = 5
"scenario.start_speed_kmh" = {{distribution = "normal", mean = 60.0, std = 3.0}}
[statistics]
confidence = 0.95
target_width = {target}
first = 10
step = 10
[[limits]]
metric = "final_speed_kmh"
value = 59.0
source = "synthetic"
""")
    return path


def test_stopping_rule_stops_when_the_interval_is_narrow_enough(tmp_path):
    spec = load_batch(_file(tmp_path, target=0.4, budget=60))
    outcome = run_batch(spec, tmp_path / "a", backend="serial", progress=False,
                        run_report=False)
    est = outcome.statistics[0]
    assert est["exceedance"]["width"] <= 0.4
    assert outcome.total < 60 and outcome.total % 10 == 0
    # the round before did not meet the target (else the batch would have stopped there)
    before = est["convergence"][outcome.total - 10 - 1]
    assert before["width"] > 0.4
    # and the count of exceedances is what the index says
    rows = store.read_index(tmp_path / "a")
    assert est["exceedance"]["k"] == sum(r["final_speed_kmh"] > 59.0 for r in rows)


def test_budget_ends_an_unreachable_target(tmp_path, capsys):
    path = _file(tmp_path, target=0.01, budget=30)
    assert main(["batch", str(path), "-o", str(tmp_path / "b"), "--backend", "serial",
                 "--no-progress"]) == 0
    assert len(store.read_index(tmp_path / "b")) == 30
    assert "P(final_speed_kmh > 59) =" in capsys.readouterr().out
    page = (tmp_path / "b" / "report.html").read_text()
    assert "Exceedance of the limits" in page and "convergence" in page
    assert store.read_json(tmp_path / "b" / "statistics.json")[0]["exceedance"]["n"] == 30
