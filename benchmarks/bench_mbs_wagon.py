"""Cost of the freight-wagon suspension on Exudyn, wheelsets held by the linear test rig.

Run: ``.venv/bin/python benchmarks/bench_mbs_wagon.py``. Builds 1 and 3 loaded C80 (11 bodies
each: car body, 2 bolsters, 4 side frames, 4 wheelsets; 8 adapter pads, 4 spring nests as
built-in linear elements; 4 wedge groups, 2 centre plates, 4 side bearings as Python law
elements) on tangent track with every wheelset on the linear rig of the unit tests (not product
contact: 8 linear elements per wagon), drops them from the unloaded state with the friction
wedges active, and times the integration (generalized-alpha, 5e-4 s, one thread). Prints
bodies, elements, wall seconds per simulated second, and the same with the law elements
replaced by built-in linear ones of equal stiffness (the cost floor of the suspension).

Measured 2026-12-15 on the shared 2-core machine: at load average 3.8, 1 wagon 0.66 and 3
wagons 1.61 s per simulated second with the law elements, 0.07 and 0.20 with all elements
linear; at load 7-8 (inflated) 1.79 / 6.31 and 0.26 / 0.72. At load 7-8 the single wagon with friction off cost 0.85, and with
the regularisation speeds raised tenfold 1.05: the wedges' sliding friction (steep regularised
branch, more Newton iterations and numerical Jacobians of Python laws) is most of the cost.
Newton's modified (Jacobian-reusing) variant changed it little (1.83 against 2.00 s). About
half of the time is in the Python laws (~46 law calls per step per wagon, ~10 us each).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.unit.mbs.rig import add_rig  # noqa: E402  (the unit tests' rig)
from trainsim3d.mbs import bogie as bogie_module  # noqa: E402
from trainsim3d.mbs import wagon as wagon_module  # noqa: E402
from trainsim3d.mbs.system import MbsModel, SolverSettings  # noqa: E402
from trainsim3d.params.mbs import load_mbs_wagon  # noqa: E402
from trainsim3d.track import load_route  # noqa: E402

SIMULATED_S = 1.0


def _run(wagons: int) -> tuple[int, float]:
    route = load_route("level_tangent_10km")
    data = load_mbs_wagon("c80")
    model = MbsModel(settings=SolverSettings(newton_absolute_tolerance=1e-3))
    handles = [wagon_module.add_wagon(model, route, wagon=data, vehicle=v + 1,
                                      s_m=route.start_m + 100.0 + 14.0 * v)
               for v in range(wagons)]
    for handle in handles:
        add_rig(model, handle.wheelsets)
    start = time.perf_counter()
    model.solve(SIMULATED_S)
    return len(model.bodies), (time.perf_counter() - start) / SIMULATED_S


def _linear_laws():
    """Swap the law elements for linear ones of similar stiffness (floor of the cost)."""
    saved = (bogie_module._wedge_law, wagon_module.centre_plate_law,
             wagon_module.side_bearing_law, bogie_module.add_spring_damper,
             wagon_module.add_spring_damper)

    def patched(original):
        def add(model, bodies, *, name, point_m, frame, stiffness=(0.0,) * 6,
                damping=(0.0,) * 6, law=None):
            if law is not None:
                stiffness, law = (1e5, 1e5, 2e9 if "plate" in name else 4e5, 5e7, 5e7, 0.0), None
            return original(model, bodies, name=name, point_m=point_m, frame=frame,
                            stiffness=stiffness, damping=damping, law=law)
        return add
    bogie_module.add_spring_damper = patched(saved[3])
    wagon_module.add_spring_damper = patched(saved[4])
    return saved


def main() -> int:
    rows = []
    for wagons in (1, 3):
        bodies, wall = _run(wagons)
        rows.append((wagons, bodies, 10 * wagons, "python laws", wall))
    saved = _linear_laws()
    try:
        for wagons in (1, 3):
            bodies, wall = _run(wagons)
            rows.append((wagons, bodies, 0, "all linear", wall))
    finally:
        (bogie_module._wedge_law, wagon_module.centre_plate_law, wagon_module.side_bearing_law,
         bogie_module.add_spring_damper, wagon_module.add_spring_damper) = saved
    print(f"{'wagons':>6} {'bodies':>6} {'law elements':>12} {'elements':>12} "
          f"{'wall s per sim s':>17}   (step 5e-4 s, generalized-alpha, 1 thread)")
    for wagons, bodies, laws, kind, wall in rows:
        print(f"{wagons:>6} {bodies:>6} {laws:>12} {kind:>12} {wall:>17.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
