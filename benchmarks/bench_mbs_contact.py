"""Cost and accuracy of the wheel-rail contact element's ways into Exudyn (12 wheelsets).

Run: ``.venv/bin/python benchmarks/bench_mbs_contact.py`` (about two minutes). Prints, per
alternative: bodies, contacts, step, integrator, wall seconds per simulated second, the share
of wall time spent in the contact user functions (calls counted during the run, times the cost
per call measured in a loop afterwards) and the accuracy of a free wheelset's lateral motion
against an implicit run at a five times smaller step (largest lateral difference over 1 s,
and the lateral amplitude left of a 2 mm start offset after 1 s).

Model: 12 free wheelsets (LM wheel on CHN60 1:40), 100 kN each on the axle, 20 m/s on tangent
track; the support models ``rigid``, ``moving_rail_mass`` (2 track masses per wheel) and
``zhai_ballasted`` (3 per wheel). The
machine is shared: timings are inflated by other users' load; compare rows of one run.
"""

from __future__ import annotations

import math
import time

import numpy as np

from trainsim3d.contact import ContactGeometry, WheelsetTrack
from trainsim3d.mbs.contact_table import build_wheel_rail_table
from trainsim3d.mbs.rails import Rails
from trainsim3d.mbs.system import MbsModel, SolverSettings
from trainsim3d.mbs.wheel_rail import WheelRailSettings, add_wheel_rail
from trainsim3d.mbs.wheelset import add_wheelset
from trainsim3d.track import load_route

N_WHEELSETS = 12
SPEED_MPS = 20.0
LOAD_N = 100e3


def _build(table, *, n, support, coupling, step_s, offset_m=0.0, numerical=False, shared=True):
    route = load_route("level_tangent_10km")
    model = MbsModel(settings=SolverSettings(step_s=step_s,
                                            connector_jacobian_numerical=numerical))
    rails = Rails(model, route, support=support)
    handles, sets = [], []
    for k in range(n):
        ws = add_wheelset(model, route, vehicle=1 + k // 4, index=1 + k % 4, s_m=100.0 + 3.0 * k,
                          mass_kg=1200.0, roll_yaw_inertia_kgm2=700.0, spin_inertia_kgm2=100.0,
                          radius_m=0.42, contact_half_spacing_m=0.7465, speed_mps=SPEED_MPS,
                          lateral_m=offset_m)
        model.add_force(ws.body, lambda t: (0.0, 0.0, -LOAD_N))
        handles.append(add_wheel_rail(model, ws, rails, table,
                                      settings=WheelRailSettings(coupling=coupling,
                                                                shared_connector=shared)))
        sets.append(ws)
    return model, rails, sets, handles


def _count_calls(model, handles):
    """Wrap every contact user function with a call counter (before the solve)."""
    counter = [0]
    connectors = {wheel._connector for h in handles for wheel in (h.left, h.right)}
    for connector in sorted(connectors):
        fn = model.mbs.GetObjectParameter(connector, "springForceTorqueUserFunction")["function"]

        def counted(*args, fn=fn):
            counter[0] += 1
            return fn(*args)
        model.mbs.SetObjectParameter(connector, "springForceTorqueUserFunction", counted)
    return counter


def _cost_per_call_s(model, handle) -> float:
    fn = model.mbs.GetObjectParameter(handle.left._connector,
                                      "springForceTorqueUserFunction")["function"]
    args = (model.mbs, 0.0, 0, [0.4199, 0.001, 0.0005], [1e-4, 1e-5, 0.3], [0.0, 20.0, 0.0],
            [0.0, 0.0, 47.6], None, None, None, None, None)
    fn(*args)
    reps = 20000
    t0 = time.perf_counter()
    for _ in range(reps):
        fn(*args)
    return (time.perf_counter() - t0) / reps


def cost_row(table, *, support, coupling, step_s=5e-4, duration_s=1.0, shared=True):
    model, rails, sets, handles = _build(table, n=N_WHEELSETS, support=support,
                                         coupling=coupling, step_s=step_s, shared=shared)
    counter = _count_calls(model, handles)
    t0 = time.perf_counter()
    c0 = time.process_time()
    model.solve(duration_s)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    per_call = _cost_per_call_s(model, handles[0])
    n_connectors = len({w._connector for h in handles for w in (h.left, h.right)})
    calls = counter[0] if coupling == "implicit" else n_connectors * duration_s / step_s
    return dict(bodies=len(model.bodies), contacts=2 * N_WHEELSETS, step=step_s,
                connectors=n_connectors, wall_per_s=wall / duration_s, cpu_per_s=cpu / duration_s,
                share=min(1.0, calls * per_call / wall),
                calls_per_step=calls / (duration_s / step_s) / n_connectors)


def lateral_history(table, *, coupling, step_s, duration_s=1.0):
    model, rails, sets, handles = _build(table, n=1, support="rigid", coupling=coupling,
                                         step_s=step_s, offset_m=2e-3)
    ys = []
    model.add_sampler(0.005, lambda t: ys.append(rails.wheelset_relative_pose(model,
                                                                               sets[0])[0]))
    model.solve(duration_s)
    return np.array(ys)


def main() -> None:
    setup = WheelsetTrack(nominal_radius_m=0.42, rail_inclination_rad=math.atan(1 / 40))
    geometry = ContactGeometry("LM", "CHN60", setup, multi_point_gap_m=5e-3)
    table = build_wheel_rail_table(geometry, y_step_m=2e-4, y_max_m=0.016,
                                   yaw_rad=(-0.02, -0.01, -0.005, 0.0, 0.005, 0.01, 0.02))
    cost_row(table, support="rigid", coupling="implicit", duration_s=0.01)  # compile, warm up
    reference = lateral_history(table, coupling="implicit", step_s=1e-4)
    print(f"{'alternative':34s} {'bodies':>6s} {'contacts':>8s} {'conn.':>5s} {'step s':>7s} "
          f"{'integrator':>10s} {'wall s/s':>8s} {'cpu s/s':>7s} {'contact':>7s} "
          f"{'calls/step':>10s} "
          f"{'max dy mm':>9s} {'y(1s) mm':>8s}")
    cases = [("rigid", "implicit", True), ("rigid", "implicit", False),
             ("rigid", "explicit", True), ("moving_rail_mass", "implicit", False),
             ("zhai_ballasted", "implicit", False), ("zhai_ballasted", "explicit", False)]
    for support, coupling, shared in cases:
        name = (f"{coupling} {'per wheelset' if shared else 'per wheel'} / {support}")
        if True:
            try:
                row = cost_row(table, support=support, coupling=coupling, shared=shared)
            except Exception as exc:  # a diverging alternative is a result, not a crash
                print(f"{name:34s} failed: {str(exc).splitlines()[0][:70]}")
                continue
            acc = ""
            if support == "rigid" and shared:
                try:
                    ys = lateral_history(table, coupling=coupling, step_s=5e-4)
                    n = min(ys.size, reference.size)
                    acc = (f"{np.max(np.abs(ys[:n] - reference[:n])) * 1e3:9.4f} "
                           f"{ys[-1] * 1e3:8.4f}")
                except Exception as exc:
                    acc = f"failed: {str(exc).splitlines()[0][:40]}"
            print(f"{name:34s} {row['bodies']:6d} "
                  f"{row['contacts']:8d} {row['connectors']:5d} {row['step']:7.0e} "
                  f"{'gen-alpha':>10s} {row['wall_per_s']:8.3f} {row['cpu_per_s']:7.3f} "
                  f"{row['share']:7.0%} {row['calls_per_step']:10.2f} "
                  f"{acc}")
    print(f"reference: implicit at 1e-4 s, y(1 s) = {reference[-1] * 1e3:.4f} mm "
          "(free wheelset, 2 mm start offset, 20 m/s)")


if __name__ == "__main__":
    main()
