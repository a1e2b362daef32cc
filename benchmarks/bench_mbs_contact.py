"""Cost and accuracy of the wheel-rail contact element's ways into Exudyn (12 wheelsets).

Run: ``.venv/bin/python benchmarks/bench_mbs_contact.py`` (a few minutes). Prints, per
alternative: bodies, contacts, step, integrator, wall seconds per simulated second, the share
of wall time spent in the contact user functions (calls counted during the run, times the cost
per call measured in a loop afterwards) and the accuracy of a free wheelset's lateral motion
against an implicit run at a five times smaller step (largest lateral difference over 1 s,
and the lateral amplitude left of a 2 mm start offset after 1 s).

Model: 12 free wheelsets (LM wheel on CHN60 1:40), 100 kN each on the axle, 20 m/s on tangent
track; the contact element's connectors (one per wheelset or per wheel, implicit or explicit)
and, for comparison, all contacts in one generic ODE2 element (calls counted per step for all
24 contacts); the support models ``rigid``, ``moving_rail_mass`` (2 track masses per wheel) and
``zhai_ballasted`` (3 per wheel). The
machine is shared: timings are inflated by other users' load; compare rows of one run.
"""

from __future__ import annotations

import math
import time

import numba
import numpy as np

from trainsim3d.contact import ContactGeometry, WheelsetTrack
from trainsim3d.contact.fast import kalker_table
from trainsim3d.mbs.contact_table import build_wheel_rail_table
from trainsim3d.mbs.rails import Rails
from trainsim3d.mbs.system import MbsModel, SolverSettings
from trainsim3d.mbs.wheel_rail import (JOINT_ROTATION, N_DIAG, WheelRailSettings, _kernel_args,
                                       _wheel_kernel, add_wheel_rail)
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


@numba.njit(cache=True)
def _rodrigues(r):  # pragma: no cover - compiled
    th = math.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
    k = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    if th < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + math.sin(th) / th * k + (1.0 - math.cos(th)) / th ** 2 * (k @ k)


@numba.njit(cache=True)
def _all_contacts(q, qt, refs, origins, frames, joint, y_axis, yaw_axis, vals_l, vals_r, irr,
                  par_l, par_r, ktab, work, out6, diag, f):  # pragma: no cover - compiled
    """Alternative (d): every wheelset's two contacts in one call, from the generalized
    coordinates (the same kernel as the connectors; kinematics relative to the anchors)."""
    for k in range(refs.shape[0]):
        p = refs[k, :3] + q[6 * k:6 * k + 3]
        rb = _rodrigues(refs[k, 3:] + q[6 * k + 3:6 * k + 6])
        jg = frames[k] @ joint
        d = jg.T @ (p - origins[k])
        vj = jg.T @ qt[6 * k:6 * k + 3]
        wj = jg.T @ (rb @ qt[6 * k + 3:6 * k + 6])
        a = jg.T @ rb @ joint
        yaw = math.atan2(-a[1, 2], a[2, 2])
        roll = math.asin(a[0, 2])
        total = np.zeros(6)
        for side in range(2):
            _wheel_kernel(d[0], d[1], d[2], yaw, roll, vj[0], vj[1], vj[2], wj[0], wj[1], wj[2],
                          1.0 - 2.0 * side, y_axis, yaw_axis, vals_l if side == 0 else vals_r,
                          irr[k, side], par_l if side == 0 else par_r, ktab, work, out6, diag)
            total -= out6
        f[6 * k:6 * k + 3] = jg @ total[:3]
        f[6 * k + 3:6 * k + 6] = rb.T @ (jg @ total[3:])


class _NoIrregularity:
    def irregularity(self, side):
        return np.zeros(5)


def generic_ode2_row(table, *, n=N_WHEELSETS, duration_s=1.0, offset_m=0.0, step_s=5e-4):
    """Rigid track, all contacts in one ObjectGenericODE2 (MbsModel.add_generalized_force)."""
    route = load_route("level_tangent_10km")
    model = MbsModel(settings=SolverSettings(step_s=step_s))
    rails = Rails(model, route, support="rigid")
    sets = []
    for k in range(n):
        ws = add_wheelset(model, route, vehicle=1 + k // 4, index=1 + k % 4, s_m=100.0 + 3.0 * k,
                          mass_kg=1200.0, roll_yaw_inertia_kgm2=700.0, spin_inertia_kgm2=100.0,
                          radius_m=0.42, contact_half_spacing_m=0.7465, speed_mps=SPEED_MPS,
                          lateral_m=offset_m if k == 0 else 0.0)
        model.add_force(ws.body, lambda t: (0.0, 0.0, -LOAD_N))
        rails.attach(ws)
        sets.append(ws)
    refs = np.array([model.reference_coordinates(ws.body) for ws in sets])
    settings = WheelRailSettings()
    ktab = kalker_table(table.poisson)
    left = _kernel_args("left", table, settings, _NoIrregularity(), ktab)
    right = _kernel_args("right", table, settings, _NoIrregularity(), ktab)
    irr = np.zeros((n, 2, 5))
    work, out6, diag, f = np.zeros((11, 2)), np.zeros(6), np.zeros(N_DIAG), np.zeros(6 * n)
    calls = [0]

    def forces(t, q, qt):
        calls[0] += 1
        origins, frames = rails.anchors()
        _all_contacts(q, qt, refs, origins, frames, JOINT_ROTATION, table.y_m, table.yaw_rad,
                      left[3], right[3], irr, left[5], right[5], ktab, work, out6, diag, f)
        return f
    model.add_generalized_force([ws.body for ws in sets], forces)
    ys = []
    model.add_sampler(0.005, lambda t: ys.append(rails.wheelset_relative_pose(model, sets[0])[0]))
    t0, c0 = time.perf_counter(), time.process_time()
    model.solve(duration_s)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return dict(bodies=len(model.bodies), contacts=2 * n, connectors=1, step=step_s,
                wall_per_s=wall / duration_s, cpu_per_s=cpu / duration_s,
                calls_per_step=calls[0] / (duration_s / step_s), y=np.array(ys))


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
    generic_ode2_row(table, n=1, duration_s=0.01)  # compile
    row = generic_ode2_row(table)
    acc = generic_ode2_row(table, n=1, offset_m=2e-3)["y"]
    n = min(acc.size, reference.size)
    print(f"{'implicit generic ODE2 / rigid':34s} {row['bodies']:6d} {row['contacts']:8d} "
          f"{row['connectors']:5d} {row['step']:7.0e} {'gen-alpha':>10s} "
          f"{row['wall_per_s']:8.3f} {row['cpu_per_s']:7.3f} {'':>7s} "
          f"{row['calls_per_step']:10.2f} {np.max(np.abs(acc[:n] - reference[:n])) * 1e3:9.4f} "
          f"{acc[-1] * 1e3:8.4f}")
    print(f"reference: implicit at 1e-4 s, y(1 s) = {reference[-1] * 1e3:.4f} mm "
          "(free wheelset, 2 mm start offset, 20 m/s)")


if __name__ == "__main__":
    main()
