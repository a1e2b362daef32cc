"""``trainsim3d diagnose RUN_DIR [--json] [-o OUTDIR]``: explain where a simulation departs."""

from __future__ import annotations

import argparse
import json
import sys

from trainsim3d.errors import InputError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from trainsim3d.validation.diagnose import DEFAULT_CANDIDATES

    parser.add_argument("run_dir", metavar="RUN_DIR", help="measured-run package folder")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object (cause, parameters, baseline, extended, "
                             "gain_pct, candidates)")
    parser.add_argument("-o", "--output", metavar="OUTDIR", default=None,
                        help="write baseline.csv, extended.csv, diagnosis.json and a report "
                             "with plots")
    parser.add_argument("--candidates", default=",".join(DEFAULT_CANDIDATES),
                        help="comma-separated causes to try (default: all)")
    parser.add_argument("--quiet", action="store_true", help="no progress messages")
    parser.add_argument("--workers", type=int, default=None,
                        help="processes fitting candidates at once (default: the machine's "
                             "cores, or $TRAINSIM3D_WORKERS); the result is the same")


def _print_text(d) -> None:
    data = d.as_dict()
    print(f"measured run {data['run']}: {data['simulations']} simulations, "
          f"{data['wall_s']:.1f} s")
    print(f"noise in the record: speed {data['noise_sigma']['speed_kmh']:.3f} km/h, coupler_A "
          f"{data['noise_sigma']['coupler_A_kN']:.2f} kN; control-log offset from the speed "
          f"information {data['offset_estimate_km']:+.3f} km")
    print("candidates (fitted on alternate blocks of the record, scored on the others):")
    print(f"  {'rank':>4}  {'cause':<20} {'held-out gain':>13} {'criterion':>9}  parameters")
    for i, c in enumerate(data["candidates"], start=1):
        params = ", ".join(f"{k}={v:.4g}" for k, v in c["parameters"].items())
        print(f"  {i:>4}  {c['cause']:<20} {c['test_gain_pct']:>12.1f}% "
              f"{c['criterion']:>9.3f}  {params}")
    if data["ambiguous"]:
        print(f"cause: ambiguous between {' and '.join(c['cause'] for c in data['confounded_causes'])}")
        for c in data["confounded_causes"]:
            print(f"  {c['cause']}: {c['explanation']} (held-out gain {c['test_gain_pct']:.1f} %, "
                  f"criterion {c['criterion']:.3f})")
        print(f"  ranking margin {data['ranking']['margin']:.3f} +- "
              f"{data['ranking']['margin_sigma']:.3f} (one standard deviation; confounded "
              f"below {data['criterion']['ambiguity_sigmas']:g}); to separate them:")
        for e in data["separating_evidence"]:
            print(f"  - {e['text']}")
    else:
        print(f"cause: {data['cause']}: {data['explanation']}")
        r = data["ranking"]
        if r["runner_up"] and r["margin"] is not None:
            sigma = (f" +- {r['margin_sigma']:.3f}" if r["margin_sigma"] is not None else "")
            print(f"  ahead of {r['runner_up']} by a margin of {r['margin']:.3f}{sigma} "
                  "(held-out criterion at the solver step)")
    b, e = data["baseline"], data["extended"]
    print(f"speed RMSE {b['speed_rmse_kmh']:.3f} -> {e['speed_rmse_kmh']:.3f} km/h, coupler_A "
          f"RMSE {b['coupler_A_rmse_kN']:.1f} -> {e['coupler_A_rmse_kN']:.1f} kN; gain "
          f"{data['gain_pct']:.1f} %")
    for note in data["residual_notes"]:
        print(f"note: {note}")


def run(args: argparse.Namespace) -> int:
    from trainsim3d.outputs import check_output_folder, write_folder_atomically
    from trainsim3d.validation.diagnose import check_candidates, diagnose
    from trainsim3d.validation.package import load_measured_run

    # everything that can be checked is checked before the diagnosis runs
    if args.output:
        check_output_folder(args.output, marker="diagnosis.json")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}")
    candidates = tuple(c.strip() for c in args.candidates.split(",") if c.strip())
    if not candidates:
        raise InputError("--candidates: give at least one cause")
    check_candidates(candidates)
    measured = load_measured_run(args.run_dir)
    say = None if (args.quiet or args.json) else (lambda text: print(f"... {text}",
                                                                     file=sys.stderr))
    d = diagnose(measured, candidates=candidates, progress=say, workers=args.workers)
    if args.output:
        from trainsim3d.validation.report import write_report

        write_folder_atomically(args.output, lambda tmp: write_report(measured, d, tmp))
    if args.json:
        print(json.dumps(d.as_dict()))
    else:
        _print_text(d)
        if args.output:
            print(f"report: {args.output}/report.html")
    return 0
