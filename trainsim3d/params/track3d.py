"""The ``[track3d]`` section of a scenario: what a 3-D run needs beyond the 1-D keys.

Layout (every key optional; defaults in brackets)::

    [track3d]
    track_model = "rigid"            # support under each wheelset: a model name in track/
                                     # ("rigid", "moving_rail_mass", "zhai_ballasted") or a path
    irregularity = "none"            # "none" | "fra" (needs fra_class, irregularity_seed)
                                     # | a measured file (trainsim3d.track irregularity format)
    fra_class = 5                    # FRA track class 1..6 when irregularity = "fra"
    irregularity_seed = 1            # random seed of the FRA realisation
    irregularity_fade_in_m = 50.0    # the irregularity ramps in ahead of the lead vehicle
    wheel_profile = "LM"             # registered name or path, both wheels
    wheel_profile_left / wheel_profile_right   # instead of wheel_profile, per side
    rail_profile = "CHN60"           # registered name or path, both rails
    rail_profile_left / rail_profile_right     # instead of rail_profile, per side
    creep_law = "shen_hedrick_elkins"   # a name of trainsim3d.contact's compiled laws (FAST_LAWS)
    rail_inclination_rad = 0.025     # rail cant (1:40 on Chinese and UIC lines)
    back_to_back_m = 1.353           # wheelset back-to-back (Chinese freight wheelsets)
    friction_top = 0.3               # wheel-rail friction on the rail head, both rails
    friction_flange = friction_top   # on the gauge face (flange contact), both rails
    friction_top_left / friction_top_right / friction_flange_left / friction_flange_right
    step_s = 5e-4                    # fixed solver step (s)
    output_interval_s = 0.01         # history sample interval (s)
    settle_s = 1.0                   # dynamic settle before t = 0 with the start speed held
    join_stiffness_n_per_m = 2e7     # plain longitudinal spring-damper between neighbours'
    join_damping_ns_per_m = 2e5      #   draft keys (until the 3-D couplers exist)
    speed_control = true             # PI on the lead body's speed at the end draft keys
    speed_control_frequency_radps = 1.0   # closed-loop natural frequency of that PI
    speed_control_damping_ratio = 1.0     # closed-loop damping ratio of that PI

Names of track models, profiles and creep laws are checked by
:func:`trainsim3d.run3d.check_track3d_names` (against the registries of trainsim3d.track and
trainsim3d.contact, before building), with the file and key named in the error; this module's loader checks types,
ranges and combinations. Friction values on the rail head and the gauge face are separate so
that dry, wet and lubricated-flange runs can be stated.
"""

from __future__ import annotations

from dataclasses import dataclass

from trainsim3d.errors import InputError
from trainsim3d.params.schema import Field, check_table

SIDES = ("left", "right")

TRACK3D = (
    Field("track_model", "str", required=False, default="rigid"),
    Field("irregularity", "str", required=False, default="none"),
    Field("fra_class", "int", required=False, default=None, min=1, max=6),
    Field("irregularity_seed", "int", required=False, default=None, min=0, max=2**31 - 1),
    Field("irregularity_fade_in_m", required=False, default=50.0, min=0.0, max=1000.0,
          dimension="length", unit="m"),
    Field("wheel_profile", "str", required=False, default=None),
    Field("wheel_profile_left", "str", required=False, default=None),
    Field("wheel_profile_right", "str", required=False, default=None),
    Field("rail_profile", "str", required=False, default=None),
    Field("rail_profile_left", "str", required=False, default=None),
    Field("rail_profile_right", "str", required=False, default=None),
    Field("creep_law", "str", required=False, default="shen_hedrick_elkins"),
    Field("rail_inclination_rad", required=False, default=0.025, min=0.0, max=0.1),
    Field("back_to_back_m", required=False, default=1.353, min=1.3, max=1.4, dimension="length",
          unit="m"),
    Field("friction_top", required=False, default=None, min=0.0, max=1.0),
    Field("friction_flange", required=False, default=None, min=0.0, max=1.0),
    Field("friction_top_left", required=False, default=None, min=0.0, max=1.0),
    Field("friction_top_right", required=False, default=None, min=0.0, max=1.0),
    Field("friction_flange_left", required=False, default=None, min=0.0, max=1.0),
    Field("friction_flange_right", required=False, default=None, min=0.0, max=1.0),
    Field("step_s", required=False, default=5e-4, min=1e-5, max=5e-3, dimension="time",
          unit="s"),
    Field("output_interval_s", required=False, default=0.01, min=1e-4, max=10.0,
          dimension="time", unit="s"),
    Field("settle_s", required=False, default=1.0, min=0.0, max=30.0, dimension="time",
          unit="s"),
    Field("join_stiffness_n_per_m", required=False, default=2e7, min=1e4, max=1e10),
    Field("join_damping_ns_per_m", required=False, default=2e5, min=0.0, max=1e8),
    Field("speed_control", "bool", required=False, default=True),
    Field("speed_control_frequency_radps", required=False, default=1.0, min=0.01, max=20.0),
    Field("speed_control_damping_ratio", required=False, default=1.0, min=0.1, max=5.0),
)
DEFAULT_WHEEL_PROFILE = "LM"
"""Chinese freight wheel tread (TB/T 449), the profile of C70/C80 wagons."""
DEFAULT_RAIL_PROFILE = "CHN60"
"""Chinese 60 kg/m rail (GB/T 2585), the rail of the C70/C80 test lines."""
DEFAULT_FRICTION = 0.3
"""Dry wheel-rail friction, a common design value (EN 14363 uses 0.3-0.4 for dry rails)."""


@dataclass(frozen=True)
class Track3dSettings:
    """Validated 3-D run settings (SI units; per-side values already resolved)."""

    track_model: str = "rigid"
    irregularity: str = "none"
    fra_class: int | None = None
    irregularity_seed: int | None = None
    irregularity_fade_in_m: float = 50.0
    wheel_profiles: tuple[str, str] = (DEFAULT_WHEEL_PROFILE, DEFAULT_WHEEL_PROFILE)
    rail_profiles: tuple[str, str] = (DEFAULT_RAIL_PROFILE, DEFAULT_RAIL_PROFILE)
    creep_law: str = "shen_hedrick_elkins"
    rail_inclination_rad: float = 0.025
    back_to_back_m: float = 1.353
    friction_top: tuple[float, float] = (DEFAULT_FRICTION, DEFAULT_FRICTION)
    friction_flange: tuple[float, float] = (DEFAULT_FRICTION, DEFAULT_FRICTION)
    step_s: float = 5e-4
    output_interval_s: float = 0.01
    settle_s: float = 1.0
    join_stiffness_n_per_m: float = 2e7
    join_damping_ns_per_m: float = 2e5
    speed_control: bool = True
    speed_control_frequency_radps: float = 1.0
    speed_control_damping_ratio: float = 1.0
    where: str = "[track3d]"


def _per_side(values: dict, key: str, default, where: str) -> tuple:
    both = values[key]
    sides = [values[f"{key}_{side}"] for side in SIDES]
    if both is not None and any(v is not None for v in sides):
        raise InputError(f"{where}: give {key} (both sides) or {key}_left/{key}_right, "
                         "not both")
    if both is not None:
        return (both, both)
    return tuple(default if v is None else v for v in sides)


def track3d_from_table(table: dict | None, *, where: str) -> Track3dSettings:
    """Check a ``[track3d]`` table; *where* names the file (``"scenarios/x.toml [track3d]"``)."""
    v = check_table({} if table is None else table, TRACK3D, where=where)
    irregularity = v["irregularity"]
    if irregularity == "fra":
        for key in ("fra_class", "irregularity_seed"):
            if v[key] is None:
                raise InputError(f"{where}: irregularity = 'fra' needs {key}")
    elif v["fra_class"] is not None or v["irregularity_seed"] is not None:
        raise InputError(f"{where}: fra_class and irregularity_seed go with irregularity = "
                         f"'fra' (irregularity is '{irregularity}')")
    top = _per_side(v, "friction_top", DEFAULT_FRICTION, where)
    flange_default = dict(zip(SIDES, top))
    flange_raw = _per_side(v, "friction_flange", None, where)
    flange = tuple(flange_default[side] if f is None else f for side, f in zip(SIDES, flange_raw))
    if v["output_interval_s"] < v["step_s"]:
        raise InputError(f"{where}: output_interval_s = {v['output_interval_s']:g} s is shorter "
                         f"than step_s = {v['step_s']:g} s")
    ratio = v["output_interval_s"] / v["step_s"]
    if abs(ratio - round(ratio)) > 1e-6 * ratio:
        raise InputError(f"{where}: output_interval_s = {v['output_interval_s']:g} s is not a "
                         f"whole multiple of step_s = {v['step_s']:g} s")
    return Track3dSettings(
        track_model=v["track_model"], irregularity=irregularity, fra_class=v["fra_class"],
        irregularity_seed=v["irregularity_seed"],
        irregularity_fade_in_m=v["irregularity_fade_in_m"],
        wheel_profiles=_per_side(v, "wheel_profile", DEFAULT_WHEEL_PROFILE, where),
        rail_profiles=_per_side(v, "rail_profile", DEFAULT_RAIL_PROFILE, where),
        creep_law=v["creep_law"], rail_inclination_rad=v["rail_inclination_rad"],
        back_to_back_m=v["back_to_back_m"], friction_top=top, friction_flange=flange,
        step_s=v["step_s"], output_interval_s=v["output_interval_s"], settle_s=v["settle_s"],
        join_stiffness_n_per_m=v["join_stiffness_n_per_m"],
        join_damping_ns_per_m=v["join_damping_ns_per_m"], speed_control=v["speed_control"],
        speed_control_frequency_radps=v["speed_control_frequency_radps"],
        speed_control_damping_ratio=v["speed_control_damping_ratio"], where=where)


PATH_SUFFIXES = (".toml", ".csv", ".prw", ".prr", ".txt", ".dat")
"""Values of ``[track3d]`` ending so are file names (resolved like the scenario's others)."""


def resolve_track3d_paths(settings: Track3dSettings, *, resolver) -> Track3dSettings:
    """``[track3d]`` values that are file names, passed through *resolver* (the scenario
    loader's: relative to the scenario file, then the repository root)."""
    from dataclasses import replace

    def fix(value: str) -> str:
        return resolver(value) if value.lower().endswith(PATH_SUFFIXES) else value

    return replace(settings, track_model=fix(settings.track_model),
                   irregularity=fix(settings.irregularity),
                   wheel_profiles=tuple(fix(v) for v in settings.wheel_profiles),
                   rail_profiles=tuple(fix(v) for v in settings.rail_profiles))
