"""Result of a 1-D run: time histories of every vehicle and coupler, saveable as files."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class LongitudinalResult:
    """Time histories sampled at ``t_s``.

    Arrays are ``(n_samples, n_vehicles)`` except ``coupler_force_n`` which is
    ``(n_samples, n_vehicles - 1)``: coupler k joins vehicles k and k+1 (0-based), tension
    positive. ``energy_j`` holds the work done on the train by each force family over the run.
    ``extremes`` (6, n_vehicles - 1), when the solver tracked them: every coupler's largest
    tension and compression over all solver steps, not only the samples, with their time and
    coupler point (rows as ``EX_*`` of :mod:`trainsim3d.longitudinal.kernel`).
    """

    t_s: np.ndarray
    position_m: np.ndarray
    speed_mps: np.ndarray
    coupler_force_n: np.ndarray
    traction_n: np.ndarray
    air_brake_n: np.ndarray
    brake_fraction: np.ndarray
    vehicle_names: tuple
    vehicle_kinds: tuple
    masses_kg: np.ndarray
    lengths_m: np.ndarray
    dt_s: float
    steps: int
    energy_j: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)
    extremes: np.ndarray | None = None
    # saved states (output sample index -> longitudinal.state.TrainState) to restart from,
    # when the solver was asked for them (solve(..., checkpoint_every=...))
    checkpoints: dict | None = field(default=None, repr=False, compare=False)

    @property
    def n_vehicles(self) -> int:
        return self.position_m.shape[1]

    def lead_position_m(self) -> np.ndarray:
        return self.position_m[:, 0]

    def lead_speed_mps(self) -> np.ndarray:
        return self.speed_mps[:, 0]

    def kinetic_energy_j(self, sample: int = -1) -> float:
        return float(0.5 * np.sum(self.masses_kg * self.speed_mps[sample] ** 2))

    def write_csv(self, directory: str | Path) -> list[Path]:
        """Write ``vehicles.csv`` (lead position and speed of every vehicle) and
        ``couplers.csv`` (every coupler force, kN) into *directory*; return the paths."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        paths = []
        n = self.n_vehicles
        header = ["time_s"] + [f"v{i + 1}_speed_kmh" for i in range(n)]
        data = np.column_stack([self.t_s, self.speed_mps * 3.6])
        path = directory / "speeds.csv"
        np.savetxt(path, data, delimiter=",", header=",".join(header), comments="", fmt="%.6g")
        paths.append(path)
        header = ["time_s"] + [f"v{i + 1}_position_m" for i in range(n)]
        data = np.column_stack([self.t_s, self.position_m])
        path = directory / "positions.csv"
        np.savetxt(path, data, delimiter=",", header=",".join(header), comments="", fmt="%.10g")
        paths.append(path)
        header = ["time_s"] + [f"c{k + 1}_kN" for k in range(n - 1)]
        data = np.column_stack([self.t_s, self.coupler_force_n / 1000.0])
        path = directory / "couplers.csv"
        np.savetxt(path, data, delimiter=",", header=",".join(header), comments="", fmt="%.6g")
        paths.append(path)
        return paths

    def save_npz(self, path: str | Path) -> Path:
        """All arrays and settings in one compressed file (loss-free)."""
        path = Path(path)
        np.savez_compressed(
            path, t_s=self.t_s, position_m=self.position_m, speed_mps=self.speed_mps,
            coupler_force_n=self.coupler_force_n, traction_n=self.traction_n,
            air_brake_n=self.air_brake_n, brake_fraction=self.brake_fraction,
            masses_kg=self.masses_kg, lengths_m=self.lengths_m,
            vehicle_names=np.array(self.vehicle_names), vehicle_kinds=np.array(self.vehicle_kinds),
            meta=np.array(json.dumps({"dt_s": self.dt_s, "steps": self.steps,
                                      "energy_j": self.energy_j, "settings": self.settings})))
        return path
