"""TRAIN_TRACK_2016 section 6.2 (Figure 22), in kind: locomotive coupler swing angles under
electric braking with the wagons behind pushing.

Run as ``.venv/bin/python examples/locomotive_coupler_swing_electric_braking.py``.

The paper's 10 000 t test train brakes electrically; its locomotive couplers swing about the
centre in tension and tilt to one side as the compression grows: the middle coupler (between
locomotives) to about 4 deg, the rear one (locomotive to wagon, whose coupler centres harder)
below 3 deg. It gives neither the formation's numbers nor the forces, so this script builds
the part of the train around those couplers in 3-D: two HXD1 and one loaded C80 on tangent
track with FRA class 5 irregularities, both locomotives in full dynamic brake, and at the
C80's rear the push of the wagons behind as a prescribed end-coupler force, ramped over
``RAMP_S`` to ``PUSH_KN`` (a 10 000 t train with two 200 t locomotives braking at their
dynamic-brake envelope: the 9 500 t behind decelerate with the train, about 800 kN) and
held. It prints the largest swing angles of the couplers between the locomotives (c1) and
between the rear locomotive and the wagon (c2), with their forces, or, when the 3-D solve
fails, their history up to the failure.

Run as ``... [seconds] [push_kN]``. Measured (2026-12-22, shipped data, seed 1): the couplers
stay within 0.05 deg of the centre while the compression builds, then both tilt to the same
side, growing about threefold per second, and the solve fails once they pass the free angle
(6 deg, the locomotives' representative ``[mbs.coupler]``): with 400 kN pushed (c1 about
-230 kN, c2 about -480 kN) the tilt starts 1 s after the ramp (c2 0.8 deg at 4.0 s, 2.4 deg
at 4.35 s) and the solve stops at 4.39 s (wheelset v1_ws7 at the flange); with 800 kN (c2 up
to -870 kN) c2 reaches -4.5/-3.1 deg (front/rear) at 3.5 s, c1 -4.4/-6.8 deg at 3.65 s, and the
solve stops at 3.71 s. So the paper's steady tilt of about 4 deg (middle) and below 3 deg
(rear) is not reproduced: in this model nothing centres a locomotive coupler inside its free
angle, and a compressed coupler pair between two vehicles on their lateral suspension
buckles. Three C80 pushed alike (700 kN: c1 about -250 kN, c2 about -480 kN, the same
coupler data) sway within 1 deg of the centre for 3 s at full push: the wagons, stiffer
laterally on their centre plates than the locomotives' bodies on flexicoil springs, hold the
same couplers straight. The paper ascribes the tilt's size to the couplers' centring ability (its restoring
moment depending on the draft gear's compression); that moment inside the free angle is what
the coupler model needs before this case can run.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from trainsim3d.errors import SolverError
from trainsim3d.longitudinal.model import connection_params
from trainsim3d.mbs import ConsistVehicle, build_consist
from trainsim3d.mbs.consist import vehicle_end
from trainsim3d.mbs.coupler import add_end_coupler
from trainsim3d.mbs.locomotive import NotchSchedule
from trainsim3d.params.mbs_vehicle import load_mbs_vehicle
from trainsim3d.params.track3d import track3d_from_table
from trainsim3d.params.vehicles import load_vehicle
from trainsim3d.track import load_route

PUSH_KN = 800.0
RAMP_S = 3.0
SETTLE_S = 1.0
SPEED_KMH = 60.0


def main(duration_s: float = 8.0, push_kn: float = PUSH_KN) -> None:
    hxd1, c80 = load_vehicle("hxd1"), load_vehicle("c80")
    vehicles = [ConsistVehicle(name="hxd1", wagon=load_mbs_vehicle("hxd1"),
                               length_m=hxd1.length_m)] * 2
    vehicles.append(ConsistVehicle(name="c80", wagon=load_mbs_vehicle("c80"),
                                   length_m=c80.length_m))
    settings = track3d_from_table({"settle_s": SETTLE_S, "output_interval_s": 0.05,
                                   "speed_control": False, "irregularity": "fra",
                                   "fra_class": 5, "irregularity_seed": 1},
                                  where="example [track3d]")
    brake = NotchSchedule([(0.0, -hxd1.traction.notches)], notches=hxd1.traction.notches)
    consist = build_consist(vehicles, load_route("level_tangent_10km"), settings=settings,
                            start_s_m=2000.0, speed_mps=SPEED_KMH / 3.6,
                            couplers=[connection_params(hxd1, hxd1),
                                      connection_params(hxd1, c80)],
                            traction=[(hxd1.traction, brake)] * 2 + [None])

    def push_n(t_s: float) -> float:
        ramp = min(max((t_s - SETTLE_S) / RAMP_S, 0.0), 1.0)
        return -1e3 * push_kn * ramp

    add_end_coupler(consist.model, vehicle_end(consist.wagons[-1], "rear"), end="rear",
                    number=3, force_n=push_n)
    started = time.process_time()
    rows = []

    def watch(t_s: float) -> None:
        if t_s >= SETTLE_S and round(t_s / 0.05) == round(t_s / 0.05, 6):
            row = {"t": t_s - SETTLE_S, "push": -push_n(t_s) * 1e-3}
            for c in consist.couplers:
                front, rear = c.swing_angles_rad(consist.model)
                row[c.number] = (1e-3 * c.axial_force_n(consist.model), np.degrees(front),
                                 np.degrees(rear))
            rows.append(row)

    consist.model.add_pre_step(watch)
    try:
        h = consist.run(duration_s, output_interval_s=0.05)
    except SolverError as exc:
        print(f"diverged: {exc}")
        for row in rows[::10] + rows[-3:]:
            print(f"t = {row['t']:5.2f} s push {row['push']:5.0f} kN  " + "  ".join(
                f"c{c} {f:7.0f} kN {a:+6.2f}/{b:+6.2f} deg" for c, (f, a, b) in
                ((k, row[k]) for k in (1, 2))))
        return
    cpu = time.process_time() - started
    print(f"{duration_s:g} s simulated in {cpu:.0f} CPU s")
    print("coupler  max |front swing|  max |rear swing|  force at end  min force")
    for c in (1, 2):
        front = np.abs(h[f"c{c}_swing_front_deg"]).max()
        rear = np.abs(h[f"c{c}_swing_rear_deg"]).max()
        force = h[f"c{c}_force_kN"]
        print(f"c{c}       {front:8.2f} deg      {rear:8.2f} deg    {force[-1]:8.0f} kN  "
              f"{force.min():8.0f} kN")
    t = h["time_s"]
    for k in range(0, len(t), 20):
        print(f"t = {t[k]:5.2f} s  v = {h['v1_speed_kmh'][k]:6.2f} km/h  "
              f"c1 {h['c1_force_kN'][k]:7.0f} kN {h['c1_swing_front_deg'][k]:+6.2f} deg  "
              f"c2 {h['c2_force_kN'][k]:7.0f} kN {h['c2_swing_front_deg'][k]:+6.2f} deg")


if __name__ == "__main__":
    main(*(float(a) for a in sys.argv[1:3]))
