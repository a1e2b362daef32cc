"""The curving-under-braking study's comparisons (CURVING_BRAKING, section 4, Figures 8 and 11).

Three parts, each printing a table and the differences, written to ``curving_braking.json`` and
``curving_braking.csv``:

* ``train``: the train model (mixed run of ``curving_under_braking_r300.toml``, the 30th car and
  its neighbours in 3-D, idling) against a single car (``curving_single_car_r300.toml``: one C80
  alone, no couplers, placed where the 30th car is at the window start, at its speed). The paper:
  outer-wheel lateral force +7.1 %, derailment coefficient +7.8 % in the train.
* ``braking``: the train braking with 50 and 140 kPa brake-pipe reductions against idling. The
  paper: +4.3 % lateral force and +4.5 % derailment coefficient at 140 kPa, the wheel unloading
  rate nearly unchanged.
* ``sweep``: the traction ratio T/N of the 30th car's guide wheelset's low-rail wheel (the mean
  over the last quarter of the span) against the curve radius (the route's circular element),
  idling (``--sweep-kpa`` adds braked sweeps). The paper: T/N rises nonlinearly with curvature.

Run (one command)::

    .venv/bin/python studies/curving_braking.py --span-s 1.5 --out results/curving_braking

The responses are the focus car's maxima over the coupled span (:mod:`trainsim3d.batch.study`);
``--span-s`` is the coupled 3-D span after the settle.

References
----------
CURVING_BRAKING, section 4.1 (Figure 8), section 4.3 (Figure 11), section 5.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from trainsim3d.batch.study import (RESPONSES, format_table, relative_change_pct,  # noqa: E402
                                    run_variant)
from trainsim3d.errors import TrainsimError  # noqa: E402
from trainsim3d.params.overrides import parse_assignments  # noqa: E402

TRAIN = ROOT / "scenarios" / "curving_under_braking_r300.toml"
SINGLE = ROOT / "scenarios" / "curving_single_car_r300.toml"
FOCUS = 31  # the 30th car, behind the leading HXD2
SHOWN = ("max_outer_Y_kN", "max_outer_YQ", "max_unloading_rate", "max_outer_Q_kN",
         "max_H_kN", "front_swing_deg", "rear_swing_deg", "front_coupler_max_abs_kN",
         "rear_coupler_max_abs_kN", "front_coupler_lateral_kN", "rear_coupler_lateral_kN",
         "traction_ratio")
PAPER_PCT = {"train vs single car": {"max_outer_Y_kN": 7.1, "max_outer_YQ": 7.8},
             "140 kPa vs idling": {"max_outer_Y_kN": 4.3, "max_outer_YQ": 4.5}}
"""The paper's differences (section 5, conclusion 1): lateral force and derailment coefficient."""


PARTS = ("train", "braking", "sweep")
"""The study's comparisons: train against single car, braking against idling, the sweep."""


def span_overrides(*, start_s: float, span_s: float, settle_s: float) -> dict:
    return {"window.start_s": start_s, "window.end_s": start_s + span_s,
            "track3d.settle_s": settle_s, "scenario.output_interval_s": 0.005}


def focus_start_state(scenario: Path, overrides: dict, *, place: int, at_s: float
                      ) -> tuple[float, float]:
    """Route position (m) and speed (km/h) of the vehicle at *place* at *at_s* in the
    scenario's 1-D pass (where the single car is put)."""
    import numpy as np

    from trainsim3d.longitudinal.solver import solve
    from trainsim3d.scenario import load_scenario

    sc = load_scenario(scenario, overrides={k: v for k, v in overrides.items()
                                            if not k.startswith(("window.", "track3d."))})
    r = solve(sc.model, sc.controls, duration_s=at_s + 1.0, start_position_m=sc.start_position_m,
              start_speed_mps=sc.start_speed_mps, output_interval_s=0.005,
              route_end_m=sc.route.end_m)
    i = int(np.argmin(np.abs(r.t_s - at_s)))
    return float(r.position_m[i, place - 1]), float(r.speed_mps[i, place - 1] * 3.6)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--parts", default=",".join(PARTS),
                    help=f"comma-separated, of: {', '.join(PARTS)}")
    ap.add_argument("--span-s", type=float, default=1.5, help="coupled 3-D span (s)")
    ap.add_argument("--settle-s", type=float, default=1.0, help="3-D settle before it (s)")
    ap.add_argument("--start-s", type=float, default=5.0, help="window start in the run (s)")
    ap.add_argument("--radii", default="250,300,400,600,800,1200", help="sweep radii (m)")
    ap.add_argument("--sweep-kpa", default="0", help="brake-pipe reductions of the sweep (kPa)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", default="results/curving_braking")
    args = ap.parse_args(argv)
    parts = {p.strip() for p in args.parts.split(",") if p.strip()}
    unknown = sorted(parts - set(PARTS))
    if unknown or not parts:
        ap.error(f"--parts {args.parts!r}: expected a comma-separated choice of "
                 f"{', '.join(PARTS)}")
    extra = parse_assignments(args.set)
    span = span_overrides(start_s=args.start_s, span_s=args.span_s, settle_s=args.settle_s)
    runs: dict[str, dict] = {}
    record: dict = {"span_s": args.span_s, "settle_s": args.settle_s, "start_s": args.start_s,
                    "overrides": extra, "runs": runs, "comparisons": {}, "paper_pct": PAPER_PCT}

    def run(label: str, scenario: Path, overrides: dict, focus: int) -> dict:
        if label not in runs:
            print(f"{label} ...", flush=True)
            try:
                runs[label] = run_variant(scenario, {**extra, **overrides}, focus_place=focus)
            except (TrainsimError, RuntimeError) as exc:  # a run that stops: reported, go on
                print(f"  FAILED: {exc}", flush=True)
                runs[label] = {"error": str(exc), "cpu_s": None, "wall_s": None,
                               "window": None}
            r = runs[label]
            if "error" not in r:
                print(f"  {r['cpu_s']:.1f} CPU s, {r['wall_s']:.1f} s wall, window "
                      f"{r['window']}", flush=True)
        return runs[label]

    def train(kpa: float, radius: float | None = None) -> dict:
        o = {**span, "driving.2.brake_pipe_reduction_kpa": kpa}
        label = f"train {kpa:g} kPa"
        if radius is not None:
            o["route.elements.3.radius_m"] = -abs(radius)
            label += f" R {radius:g} m"
        return run(label, TRAIN, o, FOCUS)

    def compare(name: str, a: dict, b: dict) -> None:
        d = relative_change_pct(a, b)
        record["comparisons"][name] = d
        print(f"\n{name} (percent)")
        print(format_table([(name, d)], SHOWN))
        for key, paper in PAPER_PCT.get(name, {}).items():
            ours = d.get(key)
            if ours is not None:
                print(f"  {key}: ours {ours:+.1f} %, paper {paper:+.1f} %, "
                      f"difference {ours - paper:+.1f} points")

    if "train" in parts:
        idle = train(0.0)
        idle_overrides = {**extra, "driving.2.brake_pipe_reduction_kpa": 0.0}
        position_m, speed_kmh = focus_start_state(TRAIN, idle_overrides, place=FOCUS,
                                                  at_s=args.start_s)
        record["single_car_start"] = {"position_m": position_m, "speed_kmh": speed_kmh}
        single = run("single car", SINGLE,
                     {**{k: v for k, v in span.items() if k != "window.start_s"},
                      "window.start_s": 0.0, "window.end_s": args.span_s,
                      "scenario.start_m": position_m, "scenario.start_speed_kmh": speed_kmh},
                     1)
        compare("train vs single car", idle, single)
    if "braking" in parts:
        idle = train(0.0)
        for kpa in (50.0, 140.0):
            compare(f"{kpa:g} kPa vs idling", train(kpa), idle)
    sweep = []
    if "sweep" in parts:
        for kpa in (float(x) for x in args.sweep_kpa.split(",")):
            for radius in (float(x) for x in args.radii.split(",")):
                r = train(kpa, radius)
                sweep.append({"kpa": kpa, "radius_m": radius, "curvature_1pkm": 1e3 / radius,
                              "traction_ratio": r["traction_ratio"],
                              "max_outer_Y_kN": r["max_outer_Y_kN"],
                              "max_outer_YQ": r["max_outer_YQ"]})
        record["sweep"] = sweep
    print("\nruns (focus car: the 30th car, consist place 31; the single car: place 1)")
    print(format_table(list(runs.items()), SHOWN))
    if sweep:
        print("\ntraction ratio against curvature")
        print(format_table([(f"{s['kpa']:g} kPa R {s['radius_m']:g} m", s) for s in sweep],
                           ("curvature_1pkm", "traction_ratio", "max_outer_Y_kN",
                            "max_outer_YQ")))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "curving_braking.json").write_text(json.dumps(record, indent=2, default=str))
    with open(out / "curving_braking.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case", *RESPONSES, "cpu_s"])
        for label, r in runs.items():
            w.writerow([label, *(r.get(k) for k in RESPONSES), r["cpu_s"]])
    print(f"\nwritten: {out / 'curving_braking.json'}, {out / 'curving_braking.csv'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
