"""trainsim3d.mbs: the 3-D rigid multibody vehicles on Exudyn (the only package importing it).

Modules: :mod:`~trainsim3d.mbs.system` (the model, solver settings, hooks, divergence checks),
:mod:`~trainsim3d.mbs.placement` (bodies placed in the track frame),
:mod:`~trainsim3d.mbs.wheelset` (the wheelset body), :mod:`~trainsim3d.mbs.scene`
(body shapes for the GLB and PNG pictures), :mod:`~trainsim3d.mbs.connectors` (six-axis
elements defined in a global frame), :mod:`~trainsim3d.mbs.bogie` (the three-piece bogie),
:mod:`~trainsim3d.mbs.wagon` (the freight wagon from a vehicle file's ``[mbs]`` data),
:mod:`~trainsim3d.mbs.locomotive` (the double-unit Bo-Bo locomotive and its motors),
:mod:`~trainsim3d.mbs.contact_table` (the contact package's search sampled for time
integration), :mod:`~trainsim3d.mbs.wheel_rail` (the wheel-rail contact element and its
outputs), :mod:`~trainsim3d.mbs.rails` (rails following the alignment, irregularities, track
masses), :mod:`~trainsim3d.mbs.consist` (a consist of 3-D wagons built, settled and run from
vehicle data: :func:`build_consist`), :mod:`~trainsim3d.mbs.joins` (plain longitudinal joins
between neighbours), :mod:`~trainsim3d.mbs.speed_control` (PI speed holding at the end draft
keys), :mod:`~trainsim3d.mbs.coupler` (couplers between 3-D vehicles: a bar between the
draft keys, rotary stop, tail and vertical friction, longitudinal law from forces.couplers),
:mod:`~trainsim3d.mbs.brake_shoe` (tread brake shoes and the brake signal). Builders return
frozen handles; Exudyn object, node and marker indices never leave this package.

Measured choices (Exudyn 1.13.6, a 33-body three-wagon model on this project's machines):

- rotation-vector (Lie group) nodes with generalized-alpha: about 3.5x faster than Euler
  parameters; Newton tolerances 1e-6 are needed with them (the defaults stalled near zero
  residual), answers unchanged to 1e-5; the absolute tolerance is 1e-4 since track masses
  stalled at 1e-6 (:class:`~trainsim3d.mbs.system.SolverSettings`);
- the sparse linear solver (EigenSparse): about 2x faster than the dense default;
- one thread: two threads with Python user functions gave non-deterministic results;
- fixed step 5e-4 s, spectral radius 0.8; explicit integrators beyond about 3e-4 s returned NaN
  while reporting success, which is why every run checks its coordinates for finiteness.
"""

__all__ = ["Consist3d", "ConsistVehicle", "build_consist"]


def __getattr__(name: str):
    """``trainsim3d.mbs.build_consist`` etc., imported on first use (the consist builder pulls
    in the wagon, contact and rail builders; ``import trainsim3d.mbs.system`` alone stays
    light)."""
    if name in __all__:
        from trainsim3d.mbs import consist

        return getattr(consist, name)
    raise AttributeError(f"module 'trainsim3d.mbs' has no attribute '{name}'")
