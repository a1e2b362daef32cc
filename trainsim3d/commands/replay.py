"""``trainsim3d replay RUN_DIR -o OUT.csv [--json] [--with CAUSE:PARAM=VALUE ...]``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from trainsim3d.errors import InputError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run_dir", metavar="RUN_DIR", help="measured-run package folder")
    parser.add_argument("-o", "--output", metavar="OUT.csv", required=True,
                        help="CSV with time_s,distance_km,speed_kmh,coupler_A_kN")
    parser.add_argument("--json", action="store_true",
                        help="print speed_rmse_kmh and coupler_A_rmse_kN against the record")
    parser.add_argument("--with", dest="extensions", action="append", default=[],
                        metavar="CAUSE:PARAM=VALUE",
                        help="apply a model extension (repeatable), or a JSON file written by "
                             "'trainsim3d diagnose'")
    parser.add_argument("--dt", type=float, default=None, help="time step in s (default: "
                        "chosen from the stiffest coupler)")


def extensions_from_args(items: list[str]) -> list:
    from trainsim3d.validation.replay import Extension, parse_extension

    extensions = []
    for item in items:
        path = Path(item)
        if path.suffix == ".json" and path.is_file():
            try:
                data = json.loads(path.read_text())
            except json.JSONDecodeError as exc:
                raise InputError(f"{path}: not valid JSON: {exc}") from None
            cause = data.get("cause")
            if cause is None:
                raise InputError(f"{path}: expected a diagnosis with a 'cause' key")
            if cause != "none":
                extensions.append(Extension(cause, dict(data.get("parameters", {}))))
        else:
            extensions.append(parse_extension(item))
    return extensions


def run(args: argparse.Namespace) -> int:
    from trainsim3d.validation.package import load_measured_run
    from trainsim3d.validation.replay import replay, replay_errors

    measured = load_measured_run(args.run_dir)
    extensions = extensions_from_args(args.extensions)
    sim = replay(measured, extensions, dt_s=args.dt)
    out = Path(args.output)
    if out.parent and not out.parent.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
    sim.write_csv(out)
    if args.json:
        result = replay_errors(measured, sim)
        result["extensions"] = [{"cause": e.cause, "parameters": e.parameters}
                                for e in extensions]
        print(json.dumps(result))
    return 0
