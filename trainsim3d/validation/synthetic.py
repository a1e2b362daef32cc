"""Synthetic measured runs: the project's own engine with a hidden effect, plus record noise.

Used by the tests and the benchmark: take a base package (its route, train and control log),
simulate the TRUE model (the declared one with hidden :class:`Extension`\\ s), add Gaussian
noise like a recorder's and write a new package folder. A hidden effect that lives in the
control log (a registry entry with ``in_control_log``: ``input_offset``) is written into it
(written km = true km + offset_km), the way a technician's offset arises; the other effects
live only in the simulated record.
"""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np

from trainsim3d.track.gis import read_gis_features
from trainsim3d.track.routes import alignment_from_gis
from trainsim3d.units import kmh_to_mps, mps_to_kmh
from trainsim3d.validation.package import CONTROL_COLUMNS, Consist, MeasuredRun
from trainsim3d.validation.replay import model_changes, replay

SPEED_NOISE_KMH = 0.15  # the format's recorder noise levels
COUPLER_NOISE_KN = 4.0


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    return '"' + str(value).replace("\\", "\\\\").replace('"', '\\"') + '"'


def _file_value(si_value: float, to_si, from_si) -> float:
    """The file-unit number that reads back as exactly *si_value* (``to_si(x) == si_value``):
    ``from_si(si_value)`` or one of its neighbouring floats, so that a package written from a
    :class:`MeasuredRun` replays bit for bit the same start state."""
    x = float(from_si(si_value))
    candidates = [x]
    up = down = x
    for _ in range(4):
        up, down = float(np.nextafter(up, np.inf)), float(np.nextafter(down, -np.inf))
        candidates += [down, up]
    for c in candidates:
        if to_si(c) == si_value:
            return c
    return x


def run_toml_text(run: MeasuredRun) -> str:
    """The ``run.toml`` of a :class:`MeasuredRun` (format version 1)."""
    lines = [f"name = {_toml_value(run.name)}", f"description = {_toml_value(run.description)}",
             "format_version = 1", "", "[start]",
             "position_km = "
             f"{_file_value(run.start_position_m, lambda km: km * 1000.0, lambda m: m / 1e3)!r}",
             f"speed_kmh = {_file_value(run.start_speed_mps, kmh_to_mps, mps_to_kmh)!r}",
             "", "[brakes]", f"system = {_toml_value(run.brake_system)}",
             f"full_application_s = {run.full_application_s!r}"]
    if run.brake_system == "pneumatic":
        lines.append(f"propagation_speed_mps = {run.propagation_speed_mps!r}")
    lines += ["", "[model]", f"coupler = {_toml_value(run.coupler_model)}",
              f"curve_resistance = {_toml_value(run.curve_resistance)}",
              f"aerodynamic = {_toml_value(run.aerodynamic)}", "", "[instrumentation]",
              f"coupler_A = {run.coupler_a}"]
    for c in run.consist:
        lines += ["", "[[consist]]", f"type = {_toml_value(c.type)}", f"count = {c.count}",
                  f"traction_group = {c.traction_group}"]
    for name, vt in run.vehicle_types.items():
        lines += ["", f'[vehicle_types."{name}"]']
        for key, value in vt.items():
            if key == "kind" or isinstance(value, str):
                lines.append(f"{key} = {_toml_value(value)}")
            elif key == "notches":
                if vt["kind"] == "locomotive":
                    lines.append(f"{key} = {int(value)}")
            elif vt["kind"] == "locomotive" or not key.startswith(("max_traction",
                                                                   "max_dynamic")):
                lines.append(f"{key} = {float(value)!r}")
    return "\n".join(lines) + "\n"


def write_controls_csv(path: Path, controls: dict) -> None:
    """Write a control log given in SI (``MeasuredRun.controls``) in the format's units."""
    km = controls["position_m"] / 1000.0
    speed_kmh = mps_to_kmh(controls["speed_mps"])
    with Path(path).open("w") as fh:
        fh.write(",".join(CONTROL_COLUMNS) + "\n")
        for k in range(len(km)):
            fh.write(f"{km[k]:.3f},{int(controls['trac1_notch'][k])},"
                     f"{int(controls['trac2_notch'][k])},{controls['brake'][k]:.3f},"
                     f"{int(round(speed_kmh[k]))}\n")


def with_air_braking(controls: dict, *, level: float = 0.08) -> dict:
    """A control log where every dynamic-brake row becomes an air-brake application of
    *level* (notches idle), released at the next row: a log that exercises the air brake."""
    out = {k: np.array(v, float) for k, v in controls.items()}
    braking = (out["trac1_notch"] < 0) | (out["trac2_notch"] < 0)
    out["trac1_notch"] = np.where(braking, 0.0, out["trac1_notch"])
    out["trac2_notch"] = np.where(braking, 0.0, out["trac2_notch"])
    out["brake"] = np.where(braking, level, 0.0)
    return out


def make_synthetic_run(base: MeasuredRun, out_dir: str | Path, *, hidden=(), seed: int,
                       duration_s: float | None = None, consist=None, coupler_a: int | None = None,
                       controls: dict | None = None, speed_noise_kmh: float = SPEED_NOISE_KMH,
                       coupler_noise_kn: float = COUPLER_NOISE_KN, dt_s: float | None = None,
                       start_position_m: float | None = None,
                       start_speed_mps: float | None = None, name: str | None = None) -> Path:
    """Write a measured-run package simulated from *base* with the *hidden* extensions.

    ``consist`` (a list of ``(type, count, traction_group)``), ``coupler_a``, ``controls``
    (SI columns as ``MeasuredRun.controls``, true positions), ``duration_s`` and the start
    state (``start_position_m``, ``start_speed_mps``) override the base's. Noise is Gaussian
    with a generator seeded by *seed*. Returns the package folder.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    hidden = tuple(hidden)
    model_ext = tuple(e for e in hidden if not e.spec.in_control_log)
    offset = model_changes(base, [e for e in hidden if e.spec.in_control_log]).offset_km
    t_end = float(base.recorded["time_s"][-1] if duration_s is None else duration_s)
    times = np.arange(0.0, t_end + 1e-9, 1.0) + float(base.recorded["time_s"][0])
    true_controls = {k: np.array(v, float) for k, v in (controls or base.controls).items()
                     if k != "line"}
    changes = {"recorded": {"time_s": times}, "controls": true_controls,
               "name": name or f"{base.name}-synthetic"}
    if consist is not None:
        changes["consist"] = tuple(Consist(t, int(n), int(g)) for t, n, g in consist)
    if coupler_a is not None:
        changes["coupler_a"] = int(coupler_a)
    if start_position_m is not None:
        changes["start_position_m"] = float(start_position_m)
    if start_speed_mps is not None:
        changes["start_speed_mps"] = float(start_speed_mps)
    truth = dataclasses.replace(base, **changes)
    sim = replay(truth, model_ext, dt_s=dt_s)
    rng = np.random.default_rng(seed)
    speed = sim.speed_kmh + rng.normal(0.0, speed_noise_kmh, sim.speed_kmh.size)
    force = sim.coupler_a_kn + rng.normal(0.0, coupler_noise_kn, sim.coupler_a_kn.size)
    # the recorder's kilometre point is precise and never runs backwards
    data = np.column_stack([sim.time_s, np.maximum.accumulate(sim.distance_km), speed, force,
                            np.clip(sim.brake_fraction, 0.0, 1.0)])
    np.savetxt(out / "recorded.csv", data, delimiter=",", comments="",
               header="time_s,distance_km,speed_kmh,coupler_A_kN,brake_cylinder_frac",
               fmt=["%.2f", "%.6f", "%.4f", "%.3f", "%.4f"])
    # the technician writes down the speed read at each row; the log covers the run: the row
    # in force at the start and the rows passed before the end
    lead_km = sim.distance_km
    km = true_controls["position_m"] / 1000.0
    before = np.flatnonzero(km <= lead_km[0])
    first = before[-1] if before.size else 0
    keep = (np.arange(km.size) >= first) & (km <= lead_km[-1])
    written = {k: v[keep] for k, v in true_controls.items()}
    seen = np.clip(km[keep], lead_km[0], lead_km[-1])
    written["speed_mps"] = kmh_to_mps(np.interp(seen, lead_km, sim.speed_kmh))
    written["position_m"] = (km[keep] + offset) * 1000.0
    write_controls_csv(out / "controls.csv", written)
    if (base.path / "track.csv").resolve() != (out / "track.csv").resolve():
        shutil.copyfile(base.path / "track.csv", out / "track.csv")
    (out / "run.toml").write_text(run_toml_text(truth))
    return out


# A locomotive and a wagon type with values of the kind a heavy-haul package declares (a
# 126 t, 3 MW locomotive of 14 notches and a 101 t coal wagon; SI units, the format's keys)
LOCOMOTIVE_TYPE = {
    "kind": "locomotive", "mass_kg": 126000.0, "length_m": 20.47,
    "davis_c0_N_per_kg": 0.0076658, "davis_cv_Ns_per_m_kg": 0.000108,
    "davis_ca_Ns2_per_m2_kg": 2.06e-05, "coupler_stiffness_N_per_m": 1.0e8,
    "coupler_damping_Ns_per_m": 1.0e6, "coupler_slack_m": 0.03987,
    "max_air_brake_N": 80000.0, "max_traction_N": 380000.0,
    "max_traction_power_W": 3.0e6, "max_dynamic_brake_N": 230000.0,
    "max_dynamic_brake_power_W": 3.0e6, "notches": 14, "wheelbase_m": 0.0}
WAGON_TYPE = {
    "kind": "wagon", "mass_kg": 101090.0, "length_m": 12.07,
    "davis_c0_N_per_kg": 0.0063625, "davis_cv_Ns_per_m_kg": 0.000108,
    "davis_ca_Ns2_per_m2_kg": 1.4918e-05, "coupler_stiffness_N_per_m": 4.0e7,
    "coupler_damping_Ns_per_m": 4.0e5, "coupler_slack_m": 0.0775,
    "max_air_brake_N": 100000.0, "max_traction_N": 0.0, "max_traction_power_W": 0.0,
    "max_dynamic_brake_N": 0.0, "max_dynamic_brake_power_W": 0.0, "notches": 0,
    "wheelbase_m": 8.31}
# a short route: level, a 1 in 200 rise with a 600 m curve on it, then a 1 in 150 fall
SHORT_TRACK_ROWS = (("0.000", "Start", 8), ("0.000", "0", 1), ("1.500", "200", 1),
                    ("1.800", "600", 2), ("2.300", "0", 3), ("3.000", "-150", 1),
                    ("4.500", "0", 1), ("8.000", "End", 8))
# control log (true kilometre points): notch up, coast, dynamic brake, notch again
SHORT_CONTROLS = {"position_m": [0.0, 1200.0, 2600.0, 3400.0], "trac1_notch": [8, 10, -6, 6],
                  "trac2_notch": [8, 10, -6, 6], "brake": [0.0, 0.0, 0.0, 0.0],
                  "speed_mps": [0.0, 0.0, 0.0, 0.0]}  # speeds: written from the record


def make_small_package(out_dir: str | Path, *, seed: int, hidden=(), wagons: int = 8,
                       duration_s: float = 120.0, start_km: float = 0.5,
                       start_speed_kmh: float = 40.0, coupler_a: int = 2,
                       name: str = "small-synthetic") -> Path:
    """Write a complete small measured-run package from nothing but this module's data:
    two locomotives (traction groups 1 and 2) ahead of *wagons* wagons on
    :data:`SHORT_TRACK_ROWS`, driven by :data:`SHORT_CONTROLS`, recorded for *duration_s*
    (the record simulated with the *hidden* extensions, noise seeded by *seed*).

    For tests and examples that need a package but not a real record."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with (out / "track.csv").open("w") as fh:
        fh.write("km,magnitude,type\n")
        fh.writelines(f"{km},{magnitude},{kind}\n" for km, magnitude, kind in SHORT_TRACK_ROWS)
    track = read_gis_features(out / "track.csv")
    base = MeasuredRun(
        path=out, name=name, description="written by trainsim3d.validation.synthetic",
        start_position_m=float(start_km) * 1000.0, start_speed_mps=kmh_to_mps(start_speed_kmh),
        brake_system="ecp", full_application_s=10.0, propagation_speed_mps=280.0,
        coupler_model="linear_slack", curve_resistance="600_over_R",
        aerodynamic="lead_vehicle_total_mass", coupler_a=int(coupler_a),
        consist=(Consist("loco", 1, 1), Consist("loco", 1, 2), Consist("wagon", wagons, 1)),
        vehicle_types={"loco": dict(LOCOMOTIVE_TYPE), "wagon": dict(WAGON_TYPE)},
        track=track, route=alignment_from_gis(track),
        controls={k: np.array(v, float) for k, v in SHORT_CONTROLS.items()},
        recorded={"time_s": np.array([0.0, float(duration_s)])})
    return make_synthetic_run(base, out, hidden=hidden, seed=seed, name=name)
