"""Studies of a scenario's variants: one focus wagon's responses per run, and their comparison.

A study (the scripts in ``studies/``) runs variants of one scenario with ``--set``-style
overrides (:func:`run_variant`, through :func:`trainsim3d.batch.adapter.run_3d`, the batch's
3-D/mixed run path) and compares the responses of one vehicle, the *focus*, across them:

* :func:`focus_responses`: from a 3-D or mixed run's histories, the focus vehicle's largest
  outer-wheel lateral force ``Y``, wheel load ``Q`` and flange-climb ratio ``Y/Q``, largest
  wheel unloading rate ``dQ/Qbar`` (any wheel), largest wheelset lateral force ``H`` (any
  axle and axle 1), the swing angles at its two ends (largest and steady: the magnitude of
  the mean; on a curve of radius R between vehicles of length L about ``L / (2 R)``), the
  axial and lateral forces of the couplers at its ends (laws of :mod:`trainsim3d.metrics`),
  and the steady traction ratio
  ``T/N`` of its guide (first) wheelset's low-rail wheel
  (:func:`trainsim3d.batch.adapter.traction_ratio_low_rail`);
* :func:`relative_change_pct`: ``100 (value - reference) / |reference|`` per response.

At an end of a mixed run's window the coupler is the 1-D chain's: its force is prescribed along
the car's centre line (:func:`trainsim3d.mbs.coupler.add_end_coupler`), so it has no swing angle
and no lateral component by construction; those responses are 0 and the coupler is flagged
``prescribed`` (the constraint of the single-mass neighbours that the window-size study of
TRAIN_TRACK_2016, section 5.2, measures).

References
----------
TRAIN_TRACK_2016, section 5.2 and Figure 17 (the window-size study).
CURVING_BRAKING, sections 4.1 and 4.3 (single car, braking, traction ratio against curvature).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from trainsim3d.errors import InputError

RESPONSES = ("max_outer_Y_kN", "max_outer_Q_kN", "max_outer_YQ", "max_unloading_rate",
             "max_H_kN", "max_H_axle1_kN", "front_swing_deg", "rear_swing_deg",
             "front_swing_mean_deg", "rear_swing_mean_deg",
             "front_coupler_max_abs_kN", "rear_coupler_max_abs_kN",
             "front_coupler_lateral_kN", "rear_coupler_lateral_kN", "traction_ratio")
"""The focus responses :func:`focus_responses` returns (plus the flags ``front_prescribed``,
``rear_prescribed``)."""


def _column(histories: Mapping[str, object], name: str) -> np.ndarray:
    if name not in histories:
        raise InputError(f"study: the run's histories have no column '{name}'")
    return np.asarray(histories[name], dtype=float)


def _max_abs(values: np.ndarray) -> float:
    return float(np.max(np.abs(values))) if values.size else 0.0


def focus_responses(histories: Mapping[str, object], *, focus_place: int, first_place: int,
                    outer_side: str | None, n_places: int | None = None,
                    boundary_force_kn: Mapping[int, object] | None = None) -> dict:
    """The responses of the vehicle at consist place *focus_place* (module docstring).

    Parameters
    ----------
    histories
        The run's histories (:meth:`trainsim3d.mbs.consist.Consist3d.run`): vehicles numbered
        from 1 in the 3-D group (``v{V}_...``), couplers by their number in the train
        (``c{K}_...``, coupler K joining places K and K+1).
    focus_place, first_place
        1-based consist places of the focus vehicle and of the first 3-D vehicle.
    outer_side
        ``"left"``/``"right"``: the outer rail of the run's curve (None: tangent or S-curve;
        then the outer-wheel responses are taken over both wheels).
    n_places
        Vehicles in the train (the focus at an end of the train has no coupler there: 0).
    boundary_force_kn
        Coupler number -> force history (kN) of the couplers at the window's ends, which the
        3-D histories do not hold (a mixed run's 1-D side: ``coupling["coupler_force_n"]``).
    """
    if focus_place < first_place:
        raise InputError(f"study: focus place {focus_place} is before the first 3-D vehicle "
                         f"{first_place}")
    v = focus_place - first_place + 1
    if outer_side not in (None, "left", "right"):
        raise InputError(f"study: outer side '{outer_side}' is not valid; valid: left, right")
    from trainsim3d.metrics import (derailment_coefficient, unloading_rate,
                                    wheelset_lateral_force_n)

    wheelsets = sorted({int(k.split("_")[1][2:]) for k in histories
                        if k.startswith(f"v{v}_ws") and k.endswith("_left_Q_kN")})
    if not wheelsets:
        raise InputError(f"study: the run has no wheels of 3-D vehicle v{v} (place "
                         f"{focus_place})")
    sides = (outer_side,) if outer_side else ("left", "right")
    y_out, q_out, yq_out, unload, h = [], [], [], [], []
    for ws in wheelsets:
        base = f"v{v}_ws{ws}"
        q = {s: _column(histories, f"{base}_{s}_Q_kN") * 1e3 for s in ("left", "right")}
        y = {s: _column(histories, f"{base}_{s}_Y_kN") * 1e3 for s in ("left", "right")}
        for s in sides:
            y_out.append(_max_abs(y[s]))
            q_out.append(float(q[s].max()))
            yq_out.append(float(derailment_coefficient(y[s], q[s], side=s).max()))
        for s, o in (("left", "right"), ("right", "left")):
            unload.append(float(np.nanmax(unloading_rate(q[s], q[o]))))
        h.append(_max_abs(wheelset_lateral_force_n(y["left"], y["right"])))
    out = {"max_outer_Y_kN": max(y_out) / 1e3, "max_outer_Q_kN": max(q_out) / 1e3,
           "max_outer_YQ": max(yq_out), "max_unloading_rate": max(unload),
           "max_H_kN": max(h) / 1e3, "max_H_axle1_kN": h[0] / 1e3}
    # couplers at the focus's ends: K = place - 1 in front (the focus at its rear key, K2),
    # K = place behind (the focus at its front key, K1)
    for end, k, swing, lateral in (("front", focus_place - 1, "swing_rear", "lateral_rear"),
                                   ("rear", focus_place, "swing_front", "lateral")):
        absent = k < 1 or (n_places is not None and k > n_places - 1)
        force = f"c{k}_force_kN"
        if absent:
            out.update({f"{end}_swing_deg": 0.0, f"{end}_swing_mean_deg": 0.0,
                        f"{end}_coupler_max_abs_kN": 0.0,
                        f"{end}_coupler_lateral_kN": 0.0, f"{end}_prescribed": False})
            continue
        prescribed = f"c{k}_{swing}_deg" not in histories
        if force in histories:
            out[f"{end}_coupler_max_abs_kN"] = _max_abs(_column(histories, force))
        elif boundary_force_kn is not None and k in boundary_force_kn:
            out[f"{end}_coupler_max_abs_kN"] = _max_abs(np.asarray(boundary_force_kn[k],
                                                                   dtype=float))
        else:
            raise InputError(f"study: no force history of coupler {k} (neither '{force}' in "
                             "the histories nor a boundary force)")
        out[f"{end}_prescribed"] = prescribed
        if prescribed:  # the 1-D chain's coupler: along the car's centre line
            out[f"{end}_swing_deg"] = out[f"{end}_swing_mean_deg"] = 0.0
            out[f"{end}_coupler_lateral_kN"] = 0.0
        else:
            angle = _column(histories, f"c{k}_{swing}_deg")
            out[f"{end}_swing_deg"] = _max_abs(angle)
            out[f"{end}_swing_mean_deg"] = abs(float(angle.mean()))
            out[f"{end}_coupler_lateral_kN"] = _max_abs(_column(histories,
                                                                f"c{k}_{lateral}_kN"))
    from trainsim3d.batch.adapter import traction_ratio_low_rail

    out["traction_ratio"] = traction_ratio_low_rail(histories, outer_side=outer_side,
                                                    vehicles=v, only=v)
    return out


def relative_change_pct(values: Mapping[str, float | None], reference: Mapping[str, float | None],
                        keys: Sequence[str] = RESPONSES) -> dict:
    """Per key ``100 (value - reference) / |reference|`` (None where either is missing, or the
    reference is 0 and the value is not; 0 where both are 0)."""
    out = {}
    for key in keys:
        a, b = values.get(key), reference.get(key)
        if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)):
            out[key] = None
        elif b == 0.0:
            out[key] = 0.0 if a == 0.0 else None
        else:
            out[key] = 100.0 * (a - b) / abs(b)
    return out


def run_variant(scenario: str | Path, overrides: Mapping[str, object], *,
                focus_place: int) -> dict:
    """Run *scenario* (fidelity "3d" or "mixed") with *overrides* and return the focus
    responses (:func:`focus_responses`) with ``cpu_s``, ``wall_s``, ``window`` (1-based
    places), ``span_s`` and ``final_speed_kmh``."""
    import time

    from trainsim3d.batch.adapter import run_3d

    started = time.perf_counter()
    run, scalars, metrics = run_3d(Path(scenario), overrides)
    places = list(metrics.get("window", {}).get("vehicles") or [])
    first = min(places) if places else 1
    n_places = metrics.get("vehicles_1d") or metrics.get("vehicles")
    boundary = None
    coupling = getattr(run.result, "coupling", None)
    if coupling is not None and len(coupling.get("coupler_force_n", ())):
        forces = np.asarray(coupling["coupler_force_n"], dtype=float)
        boundary = {k: forces[:, k - 1] / 1e3 for k in (focus_place - 1, focus_place)
                    if 1 <= k <= forces.shape[1]}
    out = focus_responses(run.result.histories, focus_place=focus_place, first_place=first,
                          outer_side=metrics.get("outer_side"), n_places=n_places,
                          boundary_force_kn=boundary)
    out.update({"cpu_s": metrics["cpu_s"], "wall_s": time.perf_counter() - started,
                "window": places, "span_s": metrics.get("span_s"),
                "final_speed_kmh": scalars.get("final_speed_kmh")})
    return out


def format_table(rows: Sequence[tuple[str, Mapping[str, object]]], keys: Sequence[str]) -> str:
    """A plain-text table: one row per ``(label, values)``, one column per key."""
    def cell(value) -> str:
        if value is None:
            return "-"
        if isinstance(value, bool):
            return "yes" if value else "no"
        if isinstance(value, float):
            return f"{value:.4g}" if abs(value) < 1e5 else f"{value:.3e}"
        return str(value)

    header = ["case", *keys]
    body = [[label, *(cell(values.get(k)) for k in keys)] for label, values in rows]
    widths = [max(len(r[i]) for r in [header, *body]) for i in range(len(header))]
    lines = ["  ".join(c.rjust(w) for c, w in zip(r, widths)) for r in [header, *body]]
    return "\n".join(lines)
