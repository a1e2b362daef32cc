"""``trainsim3d replay RUN_DIR -o OUT.csv [--json] [--with CAUSE:PARAM=VALUE ...]``."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from trainsim3d.errors import InputError

# refuse a replay whose vehicle-steps (vehicles x recorded span / step) exceed this: at the
# kernel's 13-19 ns per vehicle-step it is several minutes of computing, a mistyped --dt
MAX_VEHICLE_STEPS = 2e10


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


def _diagnosis_file(path: Path) -> list:
    from trainsim3d.validation.registry import Extension

    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise InputError(f"--with {path}: not a UTF-8 text file") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"--with {path}: not valid JSON: {exc}") from None
    except OSError as exc:
        raise InputError(f"--with {path}: cannot read ({exc.strerror or exc})") from None
    if not isinstance(data, dict) or "cause" not in data:
        raise InputError(f"--with {path}: expected a diagnosis (a JSON object with a 'cause' "
                         "key, as 'trainsim3d diagnose' writes)")
    cause, parameters = data["cause"], data.get("parameters", {})
    if not isinstance(cause, str) or not isinstance(parameters, dict):
        raise InputError(f"--with {path}: 'cause' must be a name and 'parameters' an object")
    if cause == "none":
        return []
    try:
        return [Extension(cause, dict(parameters))]
    except InputError as exc:
        raise InputError(f"--with {path}: {exc}") from None


def extensions_from_args(items: list[str]) -> list:
    from trainsim3d.validation.registry import parse_extension

    extensions = []
    for item in items:
        path = Path(item)
        if path.suffix == ".json":
            if not path.is_file():
                raise InputError(f"--with {path}: file not found")
            extensions.extend(_diagnosis_file(path))
        else:
            extensions.append(parse_extension(item))
    return extensions


def _check_dt(dt_s: float | None, measured) -> None:
    if dt_s is None:
        return
    if not (math.isfinite(dt_s) and dt_s > 0):
        raise InputError(f"--dt must be a positive time step in s, got {dt_s!r}")
    t = measured.recorded["time_s"]
    steps = float(t[-1] - t[0]) / dt_s * measured.vehicle_count
    if steps > MAX_VEHICLE_STEPS:
        raise InputError(f"--dt {dt_s:g} s: {measured.vehicle_count} vehicles over "
                         f"{float(t[-1] - t[0]):g} s are {steps:.3g} vehicle-steps, more than "
                         f"{MAX_VEHICLE_STEPS:.0e} (hours of computing); give a larger step "
                         "or none (chosen from the stiffest coupler)")


def run(args: argparse.Namespace) -> int:
    from trainsim3d.outputs import check_output_file, write_file_atomically
    from trainsim3d.validation.package import load_measured_run
    from trainsim3d.validation.replay import replay, replay_errors

    # everything that can be checked is checked before the simulation runs
    out = check_output_file(args.output)
    extensions = extensions_from_args(args.extensions)
    measured = load_measured_run(args.run_dir)
    _check_dt(args.dt, measured)
    sim = replay(measured, extensions, dt_s=args.dt)
    write_file_atomically(out, sim.write_csv)
    if args.json:
        result = replay_errors(measured, sim)
        result["extensions"] = [{"cause": e.cause, "parameters": e.parameters}
                                for e in extensions]
        print(json.dumps(result))
    return 0
