"""Air-brake system: signal propagation, cylinder filling, brake-block force and friction."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from trainsim3d.params.specs import BLOCK_FRICTION_NAMES, FILLING_CURVE_NAMES

# law codes of the compiled functions, in the order of the registries of names in params.specs
BLOCK_FRICTION_LAWS = {name: code for code, name in enumerate(BLOCK_FRICTION_NAMES)}


@njit(cache=True, inline="always")
def cast_iron_block_friction(block_force_kn, speed_kmh):
    """Cast-iron block friction (Karwatzki), PASSENGER_BRAKING eq. 14.

    ``phi = 0.6 (1.6F + 100)/(8F + 100) * (v + 100)/(5v + 100)``, F the force per block in kN,
    v in km/h.

    References
    ----------
    PASSENGER_BRAKING
    """
    f = max(block_force_kn, 0.0)
    v = abs(speed_kmh)
    return 0.6 * (1.6 * f + 100.0) / (8.0 * f + 100.0) * (v + 100.0) / (5.0 * v + 100.0)


@njit(cache=True, inline="always")
def composite_block_friction(block_force_kn, speed_kmh):
    """Composite block friction, PASSENGER_BRAKING eq. 15.

    ``phi = 0.44 (F + 20)/(4F + 20) * (v + 150)/(2v + 150)``, F per block in kN, v in km/h.

    References
    ----------
    PASSENGER_BRAKING
    """
    f = max(block_force_kn, 0.0)
    v = abs(speed_kmh)
    return 0.44 * (f + 20.0) / (4.0 * f + 20.0) * (v + 150.0) / (2.0 * v + 150.0)


@njit(cache=True, inline="always")
def block_friction(law_code, block_force_kn, speed_kmh, constant_value):
    """Friction of a brake block by law code (see ``BLOCK_FRICTION_LAWS``)."""
    if law_code == 1:
        return cast_iron_block_friction(block_force_kn, speed_kmh)
    if law_code == 2:
        return composite_block_friction(block_force_kn, speed_kmh)
    return constant_value


def block_force_from_cylinder_n(cylinder_pressure_pa, *, piston_area_m2, leverage_ratio,
                                 rigging_efficiency, cylinder_efficiency, release_spring_n,
                                 blocks_per_cylinder):
    """Force pressing one block, PASSENGER_BRAKING eq. 13: ``i eta (p S eta_cy - F_sp) / n_k`` (N).

    Never negative: below the release-spring force the block is off the wheel.

    References
    ----------
    PASSENGER_BRAKING
    """
    p = np.asarray(cylinder_pressure_pa, dtype=float)
    force = leverage_ratio * rigging_efficiency * (p * piston_area_m2 * cylinder_efficiency
                                                   - release_spring_n) / blocks_per_cylinder
    return np.maximum(force, 0.0)


def block_force_chinese_formula_n(cylinder_pressure_pa, *, cylinder_diameter_mm, leverage_ratio,
                                  rigging_efficiency, cylinders, blocks):
    """Brake-shoe pressure of TRAIN_TRACK_2016 eq. 4 (Chinese traction-calculation rule), in N.

    ``K = (pi/4) d_z^2 p_z eta_z gamma_z n_z / n_k`` with d_z in mm and p_z in kPa gives kN
    after the factor 1e-6; here inputs are converted so that the result is in newtons.

    References
    ----------
    TRAIN_TRACK_2016
    """
    p_kpa = np.asarray(cylinder_pressure_pa, dtype=float) / 1000.0
    k_kn = (math.pi / 4.0) * cylinder_diameter_mm ** 2 * p_kpa * rigging_efficiency \
        * leverage_ratio * cylinders / blocks * 1e-6
    return k_kn * 1000.0


def signal_arrival_time_s(distance_from_front_m, *, propagation_speed_mps):
    """Time for the brake command to reach a vehicle: distance / propagation speed.

    Pneumatic brake pipe: about 280 m/s in emergency (Chou & Xia 2007 section 2.1), about
    150-200 m/s in service [recalled]; ECP: simultaneous (infinite speed).

    References
    ----------
    CHOU_XIA_2007
    """
    if not math.isfinite(propagation_speed_mps):
        return np.zeros_like(np.asarray(distance_from_front_m, dtype=float))
    return np.asarray(distance_from_front_m, dtype=float) / propagation_speed_mps


@njit(cache=True, inline="always")
def slew_toward(current, target, apply_rate_per_s, release_rate_per_s, dt_s):
    """Move a brake application fraction toward its target at limited rates (linear filling).

    ECP: the command slews from 0 to 1 in ``full_application_s`` (Chou & Xia 2007, 2.1).
    Pneumatic cylinders fill at their filling rate once the signal has arrived.

    References
    ----------
    CHOU_XIA_2007
    """
    if target > current:
        return min(target, current + apply_rate_per_s * dt_s)
    return max(target, current - release_rate_per_s * dt_s)


FILLING_CURVES = {name: code for code, name in enumerate(FILLING_CURVE_NAMES)}
EXPONENTIAL_FILL_TIME_CONSTANTS = 3.0
"""An exponential cylinder reaches 95 % (1 - e^-3) of its target in the stated filling time."""


@njit(cache=True, inline="always")
def fill_toward(curve_code, current, target, apply_rate_per_s, release_rate_per_s, dt_s):
    """One step of the cylinder filling curve toward *target*.

    ``curve_code`` 0: linear at the rates (``slew_toward``: the ECP slew of Chou & Xia 2007 and
    the straight filling line of a rate-limited valve). 1: exponential, first-order lag with
    time constant ``fill_time / 3`` (the concave pressure rise of the indicator diagrams of
    PASSENGER_BRAKING Fig. 11 and CURVING_BRAKING Fig. 2), integrated exactly over the step.

    References
    ----------
    CHOU_XIA_2007
    PASSENGER_BRAKING
    CURVING_BRAKING
    """
    if curve_code == 0:
        return slew_toward(current, target, apply_rate_per_s, release_rate_per_s, dt_s)
    rate = apply_rate_per_s if target > current else release_rate_per_s
    decay = math.exp(-EXPONENTIAL_FILL_TIME_CONSTANTS * rate * dt_s)
    return target + (current - target) * decay
