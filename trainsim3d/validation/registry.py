"""The registry of diagnosis causes: one entry per cause a diagnosis can name.

Each :class:`Cause` holds everything the project knows about it: its parameters (name, unit,
the range a value may take and the range the fitter searches), the fitter, the plain-words
description, and how it changes the declared model for a replay (``apply``, which edits a
:class:`~trainsim3d.validation.replay.ModelChanges`). Adding a cause is one entry in
:data:`CAUSES` (and its fitter and model change, if no existing one serves).

The cause names and parameter names of the measured-run format ("What a diagnosis names") are
part of the format: ``none``, ``input_offset``, ``coupler_damping``, ``running_resistance``,
``vehicle_mass``, ``locomotive_fault``, ``brake_delay``, ``adhesion_limit``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass, field

from trainsim3d.errors import InputError, closest_name
from trainsim3d.validation import causes as fitters
from trainsim3d.validation.replay import ModelChanges


@dataclass(frozen=True)
class Parameter:
    """A cause parameter: its unit, the values it may take (``low``..``high``, checked on
    every extension, e.g. ``replay --with``) and the range the fitter searches
    (``fit_low``..``fit_high`` on ``grid_points`` points, logarithmic if ``log``)."""

    name: str
    unit: str
    low: float
    high: float
    fit_low: float = math.nan
    fit_high: float = math.nan
    grid_points: int = 0
    log: bool = False  # a positive scale or speed: searched and polished in log(value)
    integer: bool = False  # a vehicle number


@dataclass(frozen=True)
class Cause:
    """One cause: parameters, fitter, words, and its change of the declared model."""

    name: str
    parameters: tuple[Parameter, ...]
    words: str  # plain words, formatted with the parameters
    apply: Callable  # apply(changes, parameters, run): edit a ModelChanges for the replay
    fitter: Callable | None = None  # fitter(ev, base, cause) -> CandidateFit
    statistic: str = "objective"  # "objective" (pointwise) or "jitter" (coupler-force level)
    # expensive fits first in the worker pool (lower = earlier), measured on the sample (CPU s
    # under load): coupler damping 30 (ten solver-step simulations whatever the run), a
    # locomotive fault 9-28, an adhesion zone 2-22 (both cheap when their starts explain
    # nothing), the log offset 13, one-parameter causes about 10
    fit_cost: int = 9
    in_control_log: bool = False  # the effect lives in the control log, not the train
    # observable(run) -> False when the cause cannot change this run's simulation at all
    # (then it is scored as the nominal model without a simulation: causes.unobservable_fit)
    observable: Callable | None = None

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def parameter(self, name: str) -> Parameter:
        return next(p for p in self.parameters if p.name == name)

    def extension(self, parameters: dict) -> Extension:
        """This cause with *parameters*, checked (:class:`Extension`)."""
        return Extension(self.name, dict(parameters))


def _interval_is_ordered(cause: str, p: dict) -> None:
    if p["from_km"] > p["to_km"]:
        raise InputError(f"cause '{cause}': the zone is reversed: from_km = {p['from_km']:g} km "
                         f"is beyond to_km = {p['to_km']:g} km")


def _has_air_brake(run) -> bool:
    """A brake command's propagation changes the run only if the control log applies the air
    brake somewhere (the dynamic brake acts on each locomotive at once)."""
    return bool((run.controls["brake"] > 0.0).any())


def _apply_none(changes: ModelChanges, p: dict, run) -> None:
    return None


def _apply_offset(changes: ModelChanges, p: dict, run) -> None:
    changes.offset_km += p["offset_km"]


def _apply_damping(changes: ModelChanges, p: dict, run) -> None:
    changes.damping_scale *= p["damping_scale"]


def _apply_resistance(changes: ModelChanges, p: dict, run) -> None:
    changes.resistance_scale *= p["resistance_scale"]


def _apply_mass(changes: ModelChanges, p: dict, run) -> None:
    changes.mass_scale *= p["mass_scale"]


def _apply_fault(changes: ModelChanges, p: dict, run) -> None:
    _interval_is_ordered("locomotive_fault", p)
    vehicle = int(p["vehicle"])
    kinds = [run.vehicle_types[t]["kind"] for t in run.vehicle_type_names()]
    if not 1 <= vehicle <= len(kinds) or kinds[vehicle - 1] != "locomotive":
        locos = [i + 1 for i, k in enumerate(kinds) if k == "locomotive"]
        raise InputError(f"cause 'locomotive_fault': vehicle {vehicle} is not a locomotive of "
                         f"this train; locomotives are {locos}")
    changes.faults.append((vehicle - 1, p["from_km"], p["to_km"]))


def _apply_brake_delay(changes: ModelChanges, p: dict, run) -> None:
    changes.propagation_speed_mps = p["propagation_speed_mps"]


def _apply_adhesion(changes: ModelChanges, p: dict, run) -> None:
    _interval_is_ordered("adhesion_limit", p)
    changes.adhesion.append((p["adhesion_coefficient"], p["from_km"], p["to_km"]))


# Allowed ranges (checked on every extension) hold any value a real train could show and
# refuse the absurd ones that a typing or unit mistake gives (mass_scale = 1e-30): wagons
# from nearly empty to five times their declared mass, resistance 0.05 to 20 times, damping
# 1e-8 to 1000 times the declared value (Chou & Xia 2007, section 3.6, compare d = 0 to d = k,
# scales 0 to 100 of a declared 1e-2 k), the brake command from walking pace to 10 km/s,
# adhesion 0.005 to 2, a log offset of +-20 km. The fitting ranges lie inside them.
# kilometre points a zone may name (the range of a package's [start] position_km)
_FROM_KM = Parameter("from_km", "km", -1e4, 1e5)
_TO_KM = Parameter("to_km", "km", -1e4, 1e5)

CAUSES: dict[str, Cause] = {c.name: c for c in (
    Cause("none", (), "the declared model explains the record within its noise", _apply_none),
    Cause("input_offset", (Parameter("offset_km", "km", -20.0, 20.0),),
          "the control log's kilometre points are offset by {offset_km:+.3f} km "
          "(logged point = true point + offset)", _apply_offset,
          fitter=fitters.fit_input_offset, fit_cost=3, in_control_log=True),
    Cause("coupler_damping",
          (Parameter("damping_scale", "", 1e-8, 1e3, 0.1, 10.0, 9, log=True),),
          "the coupler damping is {damping_scale:.3g} times the declared value",
          _apply_damping, fitter=fitters.fit_coupler_damping, statistic="jitter", fit_cost=0),
    Cause("running_resistance",
          (Parameter("resistance_scale", "", 0.05, 20.0, 0.3, 3.0, 7, log=True),),
          "the running resistance (c0 and cv) is {resistance_scale:.3g} times the declared "
          "value", _apply_resistance, fitter=fitters.fit_scalar),
    Cause("vehicle_mass", (Parameter("mass_scale", "", 0.2, 5.0, 0.5, 1.6, 7, log=True),),
          "the wagons weigh {mass_scale:.3g} times the declared mass", _apply_mass,
          fitter=fitters.fit_scalar),
    Cause("locomotive_fault",
          (Parameter("vehicle", "", 1, 100000, integer=True), _FROM_KM, _TO_KM),
          "locomotive {vehicle:d} gives no traction or dynamic brake between km {from_km:.2f} "
          "and {to_km:.2f}", _apply_fault, fitter=fitters.fit_locomotive_fault, fit_cost=1),
    Cause("brake_delay",
          (Parameter("propagation_speed_mps", "m/s", 1.0, 1e4, 20.0, 2000.0, 6, log=True),),
          "the brake command travels down the train at {propagation_speed_mps:.0f} m/s "
          "instead of reaching every vehicle at once", _apply_brake_delay,
          fitter=fitters.fit_scalar, observable=_has_air_brake),
    Cause("adhesion_limit",
          (Parameter("adhesion_coefficient", "", 0.005, 2.0, log=True), _FROM_KM, _TO_KM),
          "locomotive traction is capped by adhesion mu = {adhesion_coefficient:.3f} between "
          "km {from_km:.2f} and {to_km:.2f}", _apply_adhesion,
          fitter=fitters.fit_adhesion_limit, fit_cost=2),
)}
DIAGNOSABLE = tuple(name for name, c in CAUSES.items() if c.fitter is not None)


def cause(name: str, *, where: str = "") -> Cause:
    """The registry entry of *name* (a clear error for an unknown one)."""
    if name not in CAUSES:
        prefix = f"{where}: " if where else ""
        raise InputError(f"{prefix}unknown cause '{name}'{closest_name(name, CAUSES)}; valid: "
                         f"{', '.join(CAUSES)}")
    return CAUSES[name]


def _check_value(c: Cause, p: Parameter, value) -> None:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not math.isfinite(value):
        raise InputError(f"cause '{c.name}': parameter '{p.name}' must be a finite number, "
                         f"got {value!r}")
    unit = f" {p.unit}" if p.unit else ""
    if p.integer and value != int(value):
        raise InputError(f"cause '{c.name}': parameter '{p.name}' must be a whole number, "
                         f"got {value!r}")
    if not p.low <= value <= p.high:
        if p.log and not value > 0:
            raise InputError(f"cause '{c.name}': '{p.name}' must be > 0, got {value!r}")
        raise InputError(f"cause '{c.name}': {p.name} = {value:g}{unit} is outside the "
                         f"cause's range [{p.low:g}, {p.high:g}]{unit}")


@dataclass(frozen=True)
class Extension:
    """One model extension (a cause with its parameters), e.g. ``input_offset: offset_km``.

    Checked on creation: a known cause, exactly its parameters, each a finite number inside
    the cause's range (:class:`Parameter`), zone edges in order."""

    cause: str
    parameters: dict = field(default_factory=dict)

    def __post_init__(self):
        c = cause(self.cause)
        expected = c.parameter_names
        for key in self.parameters:
            if key not in expected:
                raise InputError(f"cause '{self.cause}': unknown parameter '{key}'"
                                 f"{closest_name(key, expected)}; valid: "
                                 f"{', '.join(expected) or 'none'}")
        for p in c.parameters:
            if p.name not in self.parameters:
                raise InputError(f"cause '{self.cause}': missing parameter '{p.name}'")
            _check_value(c, p, self.parameters[p.name])
        if "from_km" in expected:
            _interval_is_ordered(self.cause, self.parameters)

    @property
    def spec(self) -> Cause:
        return CAUSES[self.cause]

    def apply(self, changes: ModelChanges, run) -> None:
        """Change the declared model of *run* (through *changes*) as this cause says."""
        self.spec.apply(changes, self.parameters, run)


def parse_extension(text: str) -> Extension:
    """Parse ``CAUSE:PARAM=VALUE[,PARAM=VALUE...]`` (the ``replay --with`` syntax)."""
    name, _, rest = text.partition(":")
    params = {}
    for item in filter(None, (p.strip() for p in rest.split(","))):
        key, eq, value = item.partition("=")
        if not eq:
            raise InputError(f"--with {text!r}: expected CAUSE:PARAM=VALUE, got {item!r}")
        if key.strip() in params:
            raise InputError(f"--with {text!r}: {key.strip()} is given twice")
        try:
            params[key.strip()] = float(value)
        except ValueError:
            raise InputError(f"--with {text!r}: value of {key.strip()} must be a number, "
                             f"got {value!r}") from None
    c = cause(name.strip(), where=f"--with {text!r}")
    for p in c.parameters:
        value = params.get(p.name)
        if p.integer and value is not None and math.isfinite(value) and value == int(value):
            params[p.name] = int(value)
    try:
        return Extension(c.name, params)
    except InputError as exc:
        raise InputError(f"--with {text!r}: {exc}") from None


def describe(name: str, parameters: dict) -> str:
    """The cause in plain words."""
    c = cause(name)
    p = {k: (int(v) if c.parameter(k).integer else v) for k, v in parameters.items()}
    return c.words.format(**p)


def fit_candidate(name: str, ev, base=()):
    """Fit cause *name*'s parameters on the fitting part of the record (on top of *base*)."""
    c = cause(name)
    if c.fitter is None:
        raise InputError(f"cause '{name}' has no fitter; diagnosable causes: "
                         f"{', '.join(DIAGNOSABLE)}")
    if c.observable is not None and not c.observable(ev.run):
        return fitters.unobservable_fit(ev, tuple(base), c)
    return c.fitter(ev, tuple(base), c)
