"""Command line: a thin layer that parses arguments and calls the library.

Each command lives in a module that offers ``add_arguments(parser)`` and ``run(args) -> int``.
Errors of the :class:`~trainsim3d.errors.TrainsimError` family, and command lines that cannot be
parsed, are printed in one line and the process exits with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from trainsim3d import __version__
from trainsim3d.errors import TrainsimError

# command words -> (module, help). Nested commands ("track plot") are written with a space.
COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("trainsim3d.commands.run", "run a scenario file and write its results and report"),
    "batch": ("trainsim3d.commands.batch", "run a scenario batch into a resumable results store"),
    "report": ("trainsim3d.commands.report", "write the HTML report of a batch output folder"),
    "replay": ("trainsim3d.commands.replay", "simulate a measured-run package as it declares"),
    "diagnose": ("trainsim3d.validation.cli", "explain where a simulation departs from a record"),
    "track plot": ("trainsim3d.track.cli", "draw a route: plan, curvature, cant, profile"),
    "contact plot": ("trainsim3d.contact.cli", "draw wheel/rail contact geometry and creep laws"),
}


class UsageError(TrainsimError):
    """A command line that argparse cannot parse (unknown option, missing or bad value)."""


class _Parser(argparse.ArgumentParser):
    """argparse with its errors in one line (argparse prints the usage and a second line)."""

    def error(self, message: str):  # noqa: D401 - argparse's hook
        raise UsageError(f"{self.prog}: {message} (see '{self.prog} --help')")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="trainsim3d", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"trainsim3d {__version__}")
    top = parser.add_subparsers(dest="command", metavar="COMMAND")
    groups: dict[str, argparse._SubParsersAction] = {}
    for words, (module_name, help_text) in COMMANDS.items():
        parts = words.split()
        if len(parts) == 1:
            sub = top.add_parser(parts[0], help=help_text, description=help_text)
        else:
            if parts[0] not in groups:
                group_parser = top.add_parser(parts[0], help=f"{parts[0]} commands")
                groups[parts[0]] = group_parser.add_subparsers(dest="subcommand", metavar="SUB")
            sub = groups[parts[0]].add_parser(parts[1], help=help_text, description=help_text)
        sub.set_defaults(_module=module_name)
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if not exc.name or not exc.name.startswith("trainsim3d"):
                raise
            sub.set_defaults(_missing=str(exc))
            continue
        module.add_arguments(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except UsageError as exc:
        print(f"trainsim3d: error: {exc}", file=sys.stderr)
        return 2
    if not getattr(args, "_module", None):
        parser.print_help()
        return 1
    if getattr(args, "_missing", None):
        print(f"trainsim3d: this command is not available: {args._missing}", file=sys.stderr)
        return 2
    module = importlib.import_module(args._module)
    try:
        return int(module.run(args) or 0)
    except TrainsimError as exc:
        print(f"trainsim3d: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("trainsim3d: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
