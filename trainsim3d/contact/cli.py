"""``trainsim3d contact plot WHEEL RAIL -o DIR``: contact geometry and creep-law pictures.

Writes ``profiles_contact.png`` (the two profiles with the contact points over a range of
lateral shifts), ``radius_angle.png`` (rolling-radius difference and contact angles against the
shift, with the equivalent conicity in the title) and ``creep_laws.png`` (longitudinal creep
force against creepage for every registered law, Hertz patch of the centred wheelset).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from trainsim3d.contact.creep import CREEP_LAWS, creep_forces
from trainsim3d.contact.geometry import (ContactGeometry, WheelsetTrack, contact_table,
                                         equivalent_conicity)
from trainsim3d.contact.hertz import hertz_ellipse
from trainsim3d.errors import InputError
from trainsim3d.outputs import writable_folder


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("wheel", metavar="WHEEL", help="wheel profile name (S1002, LM, AAR1B) "
                        "or file")
    parser.add_argument("rail", metavar="RAIL", help="rail profile name (UIC60, CHN60, 136RE) "
                        "or file")
    parser.add_argument("-o", "--output-dir", required=True, type=Path, help="output folder")
    parser.add_argument("--max-shift-mm", type=float, default=10.0,
                        help="largest lateral shift (default 10 mm)")
    parser.add_argument("--rail-inclination", type=float, default=None,
                        help="rail cant as 1/N, e.g. 40 (default: 40 for unrotated rails, "
                        "none for the already canted Manchester UIC60)")
    parser.add_argument("--wheel-load-kn", type=float, default=100.0,
                        help="wheel load for the creep curves (default 100 kN)")
    parser.add_argument("--friction", type=float, default=0.3, help="friction (default 0.3)")


def _check_arguments(args: argparse.Namespace) -> None:
    """Every numeric option in its range (NaN fails each comparison, so it is refused too)."""
    if not 0.5 <= args.max_shift_mm <= 20.0:
        raise InputError(f"--max-shift-mm: expected 0.5 to 20 mm, got {args.max_shift_mm!r}")
    if args.rail_inclination is not None and not 1.0 <= args.rail_inclination <= 1e4:
        raise InputError(f"--rail-inclination: expected N of a 1:N cant in [1, 10000] (40 for "
                         f"1:40), got {args.rail_inclination!r}")
    if not 0.0 < args.wheel_load_kn <= 1000.0:
        raise InputError(f"--wheel-load-kn: expected a wheel load in (0, 1000] kN, got "
                         f"{args.wheel_load_kn!r}")
    if not 0.0 < args.friction <= 1.0:
        raise InputError(f"--friction: expected a friction coefficient in (0, 1], got "
                         f"{args.friction!r}")


def _setup(args: argparse.Namespace, geometry_rail_name: str) -> WheelsetTrack:
    if args.rail_inclination is not None:
        inclination = 1.0 / args.rail_inclination
    else:
        inclination = 0.0 if geometry_rail_name.upper() in ("UIC60", "MBENCH_UIC60_V3") else 1 / 40
    return WheelsetTrack(rail_inclination_rad=inclination)


def run(args: argparse.Namespace) -> int:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _check_arguments(args)
    probe = ContactGeometry(args.wheel, args.rail)
    geometry = ContactGeometry(probe.wheel, probe.rail, _setup(args, probe.rail.name))
    out = writable_folder(args.output_dir)
    # text as typed: a profile named with '$' is not read as mathtext
    with plt.rc_context({"text.parse_math": False}):
        _plot(args, probe, geometry, out, plt)
    print(f"wrote {out / 'profiles_contact.png'}, {out / 'radius_angle.png'}, "
          f"{out / 'creep_laws.png'}")
    return 0


def _plot(args: argparse.Namespace, probe: ContactGeometry, geometry: ContactGeometry,
          out: Path, plt) -> None:
    y = np.linspace(-args.max_shift_mm, args.max_shift_mm, 81) * 1e-3
    table = contact_table(geometry, y)

    # 1. profiles with contact points (right wheel on the right rail, local frame)
    side = geometry.side
    fig, ax = plt.subplots(figsize=(8, 5))
    ax.plot(side.rail_y_m * 1e3, side.rail_zup_m * 1e3, "k-", lw=1.2,
            label=f"rail {probe.rail.name}")
    wheel_z0 = side.rail_zup_m.max()
    ax.plot(side.wheel_y_m * 1e3, (wheel_z0 - (side.radius_m - geometry.setup.nominal_radius_m))
            * 1e3 + 5.0, "b-", lw=1.2, label=f"wheel {probe.wheel.name} (lifted 5 mm)")
    colors = plt.cm.viridis((y - y[0]) / (y[-1] - y[0]))
    for k in range(y.size):
        rail_y = table.rail_y_right_m[k]
        ax.plot(rail_y * 1e3, np.interp(rail_y, side.rail_y_m, side.rail_zup_m) * 1e3, "o",
                color=colors[k], ms=3)
    ax.set_xlabel("lateral position (mm, right rail, field side right)")
    ax.set_ylabel("height (mm)")
    ax.set_title("contact points on the rail for shifts "
                 f"{-args.max_shift_mm:g} to {args.max_shift_mm:g} mm (colour)")
    ax.legend()
    ax.set_aspect("equal", adjustable="datalim")
    fig.savefig(out / "profiles_contact.png", dpi=120)
    plt.close(fig)

    # 2. rolling-radius difference and contact angles
    amp = min(3e-3, y[-1])
    gamma = float(equivalent_conicity(y, table.rolling_radius_difference_m, amp))
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    a1.plot(y * 1e3, table.rolling_radius_difference_m * 1e3)
    a1.set_ylabel("r_right - r_left (mm)")
    a1.set_title(f"{probe.wheel.name} / {probe.rail.name}: equivalent conicity at "
                 f"{amp * 1e3:g} mm = {gamma:.3f}")
    a2.plot(y * 1e3, np.degrees(table.angle_right_rad), label="right")
    a2.plot(y * 1e3, np.degrees(table.angle_left_rad), label="left")
    a2.set_ylabel("contact angle (deg)")
    a2.set_xlabel("lateral shift of the wheelset (mm, to the right)")
    a2.legend()
    fig.savefig(out / "radius_angle.png", dpi=120)
    plt.close(fig)

    # 3. creep-force curves of each law at the centred-wheelset Hertz patch
    mid = y.size // 2
    load = args.wheel_load_kn * 1e3
    a_m, b_m, _ = hertz_ellipse(table.curv_x_right[mid], table.curv_y_right[mid],
                                normal_force_n=load)
    creep = np.linspace(0.0, 0.02, 121)
    fig, ax = plt.subplots(figsize=(7, 5))
    for law in CREEP_LAWS:
        fx, _, _ = creep_forces(law, normal_force_n=load, creepage_x=creep, creepage_y=0.0,
                                spin_per_m=0.0, a_m=float(a_m), b_m=float(b_m),
                                friction=args.friction, speed_mps=20.0)
        ax.plot(creep * 100, -fx / load, label=law)
    ax.set_ylim(0, 1.5 * args.friction)
    ax.set_xlabel("longitudinal creepage (%)")
    ax.set_ylabel("-Fx / N")
    ax.set_title(f"creep laws, a = {float(a_m) * 1e3:.1f} mm, b = {float(b_m) * 1e3:.1f} mm, "
                 f"N = {args.wheel_load_kn:g} kN, V = 20 m/s")
    ax.legend()
    fig.savefig(out / "creep_laws.png", dpi=120)
    plt.close(fig)
