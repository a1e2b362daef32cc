"""Window-size study: the same train and curve with N = 1, 3, 5, 7 wagons in 3-D around one
focus wagon; the focus wagon's responses per N and their differences from N = 7.

The 2016 heavy-haul train-track model's section 5.2 (TRAIN_TRACK_2016) ran a short C80 train
with the middle N wagons in 3-D and found that N = 1 differs strongly from N = 3, 5, 7, which
agree: the single-mass neighbours of a lone 3-D wagon hold its couplers on its centre line. Here
the train is the curving-under-braking scenario (2 HXD2 + 210 C80, R 300 m, 60 km/h, FRA class
5, 140 kPa service reduction from 2 s), the focus wagon the 30th car (consist place 31), and the
window ``[window] vehicles`` grows symmetrically around it; everything else is the same run.

Run (one command; prints the table, writes ``window_size.json`` and ``window_size.csv``)::

    .venv/bin/python studies/window_size.py --span-s 1.5 --out results/window_size

``--span-s`` is the coupled 3-D span after the settle (``[track3d] settle_s``); the window starts
at ``--start-s`` of the scenario's run. Any further ``--set KEY=VALUE`` goes to every run.

References
----------
TRAIN_TRACK_2016, section 5.2 and Figure 17.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from trainsim3d.batch.study import (RESPONSES, format_table, relative_change_pct,  # noqa: E402
                                    run_variant)
from trainsim3d.errors import TrainsimError  # noqa: E402
from trainsim3d.params.overrides import parse_assignments  # noqa: E402

SCENARIO = ROOT / "scenarios" / "curving_under_braking_r300.toml"
FOCUS = 31
SHOWN = ("max_outer_Y_kN", "max_outer_Q_kN", "max_outer_YQ", "max_unloading_rate",
         "max_H_axle1_kN", "front_swing_deg", "rear_swing_deg", "front_swing_mean_deg",
         "rear_swing_mean_deg", "front_coupler_max_abs_kN",
         "rear_coupler_max_abs_kN", "front_coupler_lateral_kN", "rear_coupler_lateral_kN")


def window_overrides(n: int, *, focus: int, start_s: float, span_s: float, settle_s: float
                     ) -> dict:
    """The overrides of one variant: N vehicles centred on *focus*, the span, the settle."""
    if n < 1 or n % 2 == 0:
        raise SystemExit(f"window size {n}: expected an odd number >= 1 (centred on the focus)")
    half = (n - 1) // 2
    return {"window.vehicles": list(range(focus - half, focus + half + 1)),
            "window.start_s": start_s, "window.end_s": start_s + span_s,
            "track3d.settle_s": settle_s,
            # the 1-D side's record of the boundary couplers at the 3-D output's 5 ms (the
            # scenario's 0.1 s misses the slack impacts' peaks)
            "scenario.output_interval_s": 0.005}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="1,3,5,7", help="window sizes N (odd), comma separated")
    ap.add_argument("--span-s", type=float, default=1.5, help="coupled 3-D span (s)")
    ap.add_argument("--settle-s", type=float, default=1.0, help="3-D settle before it (s)")
    ap.add_argument("--start-s", type=float, default=5.0, help="window start in the run (s)")
    ap.add_argument("--scenario", default=str(SCENARIO))
    ap.add_argument("--focus", type=int, default=FOCUS, help="focus wagon's consist place")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", default="results/window_size", help="folder for the JSON/CSV")
    args = ap.parse_args(argv)
    sizes = [int(x) for x in args.sizes.split(",")]
    extra = parse_assignments(args.set)
    rows, failed = [], []
    for n in sizes:
        overrides = {**extra, **window_overrides(n, focus=args.focus, start_s=args.start_s,
                                                 span_s=args.span_s, settle_s=args.settle_s)}
        started = time.process_time()
        print(f"N = {n}: window {overrides['window.vehicles']} ...", flush=True)
        try:
            r = run_variant(args.scenario, overrides, focus_place=args.focus)
        except (TrainsimError, RuntimeError) as exc:  # a run that stops: reported, go on
            print(f"  FAILED: {exc}", flush=True)
            failed.append((n, str(exc)))
            continue
        print(f"  {r['cpu_s']:.1f} CPU s, {r['wall_s']:.1f} s wall "
              f"({time.process_time() - started:.1f} CPU s here)", flush=True)
        rows.append((n, r))
    if not rows:
        print("no run completed")
        return 1
    reference = dict(rows[-1][1])
    table = [(f"N={n}", r) for n, r in rows]
    diffs = [(f"N={n} vs N={rows[-1][0]} %", relative_change_pct(r, reference)) for n, r in rows]
    print(f"\nfocus wagon: consist place {args.focus}; span {args.span_s:g} s after a "
          f"{args.settle_s:g} s settle, from {args.start_s:g} s of the run")
    print(format_table(table, SHOWN))
    print("\ndifferences from the largest window (percent; '-' where the reference is 0)")
    print(format_table(diffs, SHOWN))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    record = {"scenario": str(args.scenario), "focus_place": args.focus,
              "span_s": args.span_s, "settle_s": args.settle_s, "start_s": args.start_s,
              "overrides": extra, "runs": [{"N": n, **r} for n, r in rows],
              "failed": [{"N": n, "error": e} for n, e in failed],
              "difference_pct_vs_largest": [{"N": n, **d} for (n, _), (_, d)
                                            in zip(rows, diffs)]}
    (out / "window_size.json").write_text(json.dumps(record, indent=2, default=str))
    with open(out / "window_size.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["N", *RESPONSES, "cpu_s"])
        for n, r in rows:
            w.writerow([n, *(r.get(k) for k in RESPONSES), r["cpu_s"]])
    print(f"\nwritten: {out / 'window_size.json'}, {out / 'window_size.csv'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
