"""``trainsim3d track plot ROUTE -o DIR``: draw a route and an irregularity realisation."""

from __future__ import annotations

import argparse
import re

from trainsim3d.errors import InputError
from trainsim3d.outputs import writable_folder
from trainsim3d.track.irregularity import (FRA_WAVELENGTH_MAX_M, FRA_WAVELENGTH_MIN_M,
                                           fra_irregularity)
from trainsim3d.track.routes import load_route

IRREGULARITY_SPACING_M = 0.25
"""Grid spacing of the realisation (the default of ``fra_irregularity``)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("route", metavar="ROUTE",
                        help="route .toml file, GIS .csv table, or a name in track/")
    parser.add_argument("-o", "--output-dir", default="out/track", help="folder for the PNGs")
    parser.add_argument("--track-class", type=int, default=5, choices=range(1, 7),
                        help="FRA class of the irregularity realisation (default 5)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    parser.add_argument("--wavelength-min", type=float, default=FRA_WAVELENGTH_MIN_M,
                        help="shortest wavelength in m (default 1.524)")
    parser.add_argument("--wavelength-max", type=float, default=FRA_WAVELENGTH_MAX_M,
                        help="longest wavelength in m (default 304.8)")


WAVELENGTH_RANGE_M = (0.6, 1000.0)
"""Band edges accepted for the realisation (m): around the FRA band 1.524-304.8 m, above twice
the 0.25 m grid spacing and short of a grid no machine holds."""
MAX_REALISATION_BYTES = 2 * 1024 ** 3
BYTES_PER_POINT = 8 * 16
"""About 16 float arrays of the grid length live at once (four components, their spectra and
complex transforms, the rails)."""


def _check_arguments(args: argparse.Namespace) -> None:
    low, high = WAVELENGTH_RANGE_M
    for option, value in (("--wavelength-min", args.wavelength_min),
                          ("--wavelength-max", args.wavelength_max)):
        if not low <= value <= high:  # also refuses NaN
            raise InputError(f"{option}: expected a wavelength in [{low:g}, {high:g}] m, "
                             f"got {value!r}")
    if not args.wavelength_min < args.wavelength_max:
        raise InputError(f"--wavelength-min ({args.wavelength_min:g} m) must be shorter than "
                         f"--wavelength-max ({args.wavelength_max:g} m)")


def run(args: argparse.Namespace) -> int:
    from trainsim3d.track.plot import plot_irregularity, plot_route

    _check_arguments(args)
    route = load_route(args.route)
    # the realisation covers the route, at least 8 longest wavelengths for the spectrum
    length = max(route.length_m, 8.0 * args.wavelength_max)
    needed = length / IRREGULARITY_SPACING_M * BYTES_PER_POINT
    if needed > MAX_REALISATION_BYTES:
        raise InputError(f"{args.route}: the irregularity realisation over "
                         f"{length / 1000:.0f} km would need about {needed / 1024 ** 3:.1f} GiB "
                         f"(limit {MAX_REALISATION_BYTES / 1024 ** 3:.0f} GiB); plot a shorter "
                         "route")
    out = writable_folder(args.output_dir)
    written = [plot_route(route, out / f"{_file_name(route.name)}_route.png")]
    irregularity = fra_irregularity(route.start_m, route.start_m + length,
                                    track_class=args.track_class, seed=args.seed,
                                    wavelength_min_m=args.wavelength_min,
                                    wavelength_max_m=args.wavelength_max,
                                    spacing_m=IRREGULARITY_SPACING_M)
    written.append(plot_irregularity(
        irregularity, out / f"{_file_name(route.name)}_irregularity.png",
        track_class=args.track_class, wavelength_min_m=args.wavelength_min,
        wavelength_max_m=args.wavelength_max,
        segment_m=min(length / 4.0, 4.0 * args.wavelength_max)))
    for path in written:
        print(path)
    return 0


def _file_name(name: str) -> str:
    """A route name as a file name: path separators and other unsafe characters become '_'."""
    return re.sub(r"[^A-Za-z0-9._+-]", "_", name) or "route"
