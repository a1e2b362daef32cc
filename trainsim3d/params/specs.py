"""One vehicle's resolved longitudinal parameters in SI, as the loaders produce them.

:class:`VehicleSpec` (with its :class:`BrakeSpec` and :class:`TractionSpec`) is what a vehicle
file becomes after validation (:func:`trainsim3d.params.vehicles.load_vehicle`); the 1-D
engine (``longitudinal``) and the 3-D builders read it without importing each other. The
coupler row follows :mod:`trainsim3d.params.coupler_layout`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trainsim3d.errors import InputError

TABLE_MAX = 32  # points of a traction / dynamic-brake table
# registries of the names a vehicle file may choose (forces maps them to law codes in order)
TRACTION_LAWS = ("power_limited", "table")
BRAKE_LAWS = ("fixed_force", "blocks")
BLOCK_FRICTION_NAMES = ("constant", "cast_iron", "composite")
FILLING_CURVE_NAMES = ("linear", "exponential")
VEHICLE_KINDS = ("locomotive", "wagon", "coach")


@dataclass(frozen=True)
class TractionSpec:
    """Traction and dynamic brake of a locomotive.

    ``law`` is ``"power_limited"`` (``min(F_max, P/max(v, 1))`` scaled by n/N) or ``"table"``:
    ``table_force_n`` holds rows of effort against ``table_speed_mps``, either one row (the
    full-notch curve, scaled by n/N) or one row per notch (notch 1..N; a fractional notch
    interpolates between neighbouring rows); likewise for the dynamic brake.
    """

    notches: int
    continuous_notch: bool = False  # the notches stand for a continuous handle
    law: str = "power_limited"
    max_force_n: float = 0.0
    max_power_w: float = 0.0
    max_dynamic_brake_n: float = 0.0
    max_dynamic_brake_power_w: float = 0.0
    table_speed_mps: tuple = ()
    table_force_n: tuple = ()
    db_table_speed_mps: tuple = ()
    db_table_force_n: tuple = ()
    adhesion_coefficient: float = math.inf


@dataclass(frozen=True)
class BrakeSpec:
    """Air brake of a vehicle at full application.

    ``law = "fixed_force"``: force ``b * max_force_n`` (the measured-run declared model);
    ``law = "blocks"``: ``blocks`` blocks each pressed with ``b * block_force_max_n`` and the
    friction of ``block_friction`` (``cast_iron``, ``composite`` or ``constant``).
    ``fill_time_s`` / ``release_time_s``: full cylinder filling and release in service;
    ``emergency_fill_time_s``: filling in emergency.
    """

    law: str = "fixed_force"
    max_force_n: float = 0.0
    blocks: int = 0
    block_force_max_n: float = 0.0
    block_friction: str = "constant"
    block_friction_constant: float = 0.3
    fill_time_s: float = 10.0
    emergency_fill_time_s: float = 10.0
    release_time_s: float = 10.0
    emergency_level: float = 1.0  # cylinder pressure in emergency relative to full service
    filling_curve: str = "linear"  # or "exponential" (see trainsim3d.forces.brakes.fill_toward)

    def __post_init__(self):
        if self.filling_curve not in FILLING_CURVE_NAMES:
            raise InputError(f"brake filling_curve must be 'linear' or 'exponential', got "
                             f"{self.filling_curve!r}")


@dataclass(frozen=True)
class VehicleSpec:
    """One vehicle's longitudinal parameters (SI)."""

    name: str
    kind: str
    mass_kg: float
    length_m: float
    resistance_a_n: float
    resistance_b_ns_per_m: float
    resistance_c_ns2_per_m2: float
    curve_resistance_k_n_m: float
    coupler_params: np.ndarray
    coupler_model: str
    brake: BrakeSpec
    traction: TractionSpec | None = None
    traction_group: int = 1
    wheelbase_m: float = 0.0

    def __post_init__(self):
        where = f"vehicle '{self.name}'"
        if self.kind not in VEHICLE_KINDS:
            raise InputError(f"{where}: kind must be locomotive, wagon or coach, got {self.kind!r}")
        for attr in ("mass_kg", "length_m"):
            value = getattr(self, attr)
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"{where}: {attr} must be a positive number, got {value!r}")
        if self.kind == "locomotive" and self.traction is None:
            raise InputError(f"{where}: a locomotive needs traction parameters")
