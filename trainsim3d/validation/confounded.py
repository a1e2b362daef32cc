"""Confounded causes: the ranking margin of two candidates, its noise-based uncertainty, and
the evidence that would tell them apart.

Two causes can change the record's speed and instrumented coupler force in nearly the same
way (a zone of low adhesion on a climb caps every locomotive at ``mu m g``; a locomotive
without traction over the same zone removes one locomotive's effort: with the train at a
steady speed in the zone both take the same force off the train). The diagnosis then must not
choose silently: :func:`ranking_margin` gives the held-out margin between the two with its
uncertainty, and :func:`separating_evidence` names what would separate them.

Uncertainty of the margin (batch means): the margin is ``log(J_b / J_a)``, the log ratio of
the two candidates' held-out mean squared normalised residuals (``compare.normalised_mse``).
The residuals are correlated from sample to sample (slack action, the slow speed error), so
the samples are not independent; the held-out part's blocks (``block_s`` each, one block of
the fitting part between two of them) are taken as the independent samples. Per held-out
block ``k`` with block means ``a_k``, ``b_k`` (same samples, same record noise: paired) the
block's influence on the log ratio is ``u_k = (b_k - J_b) / J_b - (a_k - J_a) / J_a`` (delta
method), and the standard deviation of the log margin is ``sqrt(K / (K - 1) sum w_k^2
u_k^2)`` with the blocks' sample weights ``w_k`` (batch means). For two models that differ
little (``J_a ~ J_b``) this is the standard error of the mean paired difference over
``sqrt(J_a J_b)``. It contains the record's noise (each block's chi-square of ``n`` samples
scatters by ``sqrt(2/n)`` times its mean for pure noise) and the slack train's chaotic
scatter alike. Two candidates are
*confounded* when the margin is below ``AMBIGUITY_SIGMAS`` of these standard deviations.
"""

from __future__ import annotations

import math

import numpy as np

from trainsim3d.validation.compare import CHANNELS
from trainsim3d.validation.replay import replay

AMBIGUITY_SIGMAS = 2.0  # margin below this many standard deviations: the causes are confounded
EVIDENCE_SMOOTH_S = 30.0  # moving mean of the compared forces (the slack action is chaotic)


def _smooth(values: np.ndarray, width: int) -> np.ndarray:
    """Centred moving mean over *width* samples along the first axis (ends: the samples
    there are)."""
    kernel = np.ones(max(width, 1))
    den = np.convolve(np.ones(values.shape[0]), kernel, mode="same")
    cols = values.reshape(values.shape[0], -1)
    out = np.column_stack([np.convolve(cols[:, j], kernel, mode="same") / den
                           for j in range(cols.shape[1])])
    return out.reshape(values.shape)


def sample_chi2(res, sigma: dict) -> np.ndarray:
    """Per record sample: the sum over channels of ``residual^2 / sigma^2`` (the summand of
    ``compare.normalised_mse``)."""
    return sum(res.channel(name) ** 2 / sigma[name] ** 2 for name in CHANNELS)


def ranking_margin(ev, ext_a, ext_b, *, fine: bool = True) -> dict:
    """Held-out margin ``log(J_b / J_a)`` of extensions *ext_b* against *ext_a* and its
    standard deviation from the held-out blocks (module docstring), as
    ``{"log_margin", "sigma", "blocks"}``."""
    ea = sample_chi2(ev.residuals(tuple(ext_a), fine=fine), ev.sigma)
    eb = sample_chi2(ev.residuals(tuple(ext_b), fine=fine), ev.sigma)
    n = min(ea.size, eb.size)
    test = ev.test_mask[:n]
    blocks = ev.block[:n]
    ids = np.unique(blocks[test])
    counts = np.array([np.count_nonzero(test & (blocks == k)) for k in ids], float)
    da = np.array([ea[:n][test & (blocks == k)].mean() for k in ids])
    db = np.array([eb[:n][test & (blocks == k)].mean() for k in ids])
    ja = float(np.sum(counts * da) / counts.sum())
    jb = float(np.sum(counts * db) / counts.sum())
    ja, jb = max(ja, 1e-300), max(jb, 1e-300)
    # each block's influence on log(J_b / J_a) (delta method, paired)
    u = (db - jb) / jb - (da - ja) / ja
    w = counts / counts.sum()
    if ids.size > 1:
        sigma = math.sqrt(float(np.sum(w ** 2 * u ** 2)) * ids.size / (ids.size - 1))
    else:
        sigma = math.inf
    return {"log_margin": math.log(jb / ja), "sigma": sigma, "blocks": int(ids.size)}


def _zone(params: dict) -> tuple[float, float] | None:
    if "from_km" in params and "to_km" in params:
        return float(params["from_km"]), float(params["to_km"])
    return None


def separating_evidence(ev, ext_a, ext_b) -> list[dict]:
    """What would tell extension *ext_a* from *ext_b* (each a single
    :class:`~trainsim3d.validation.registry.Extension`), best first: ``[{"kind", "text",
    ...}]``. From two simulations (fitting step) of the two explanations with every coupler's
    force: the coupler where they differ most (a second instrumented coupler), the locomotive
    whose effort differs most (the locomotives' own effort records) and, for zone causes, the
    speeds run in the zone (an effort that does not depend on the speed, the adhesion cap,
    against a locomotive's power curve)."""
    run = ev.run
    sim_a = replay(run, (ext_a,), dt_s=ev.step_s((ext_a,)), all_couplers=True)
    sim_b = replay(run, (ext_b,), dt_s=ev.step_s((ext_b,)), all_couplers=True)
    ev.simulations += 2
    out = []
    noise = ev.sigma["coupler_A_kN"]
    t = sim_a.time_s
    width = int(round(EVIDENCE_SMOOTH_S / (float(np.median(np.diff(t))) if t.size > 1 else 1.0)))
    if sim_a.coupler_forces_kn is not None:
        # smoothed: two chaotic realisations of the slack action differ sample by sample
        # anywhere in the train; what separates the causes is the mean force
        diff = np.sqrt(np.mean((_smooth(sim_a.coupler_forces_kn, width)
                                - _smooth(sim_b.coupler_forces_kn, width)) ** 2, axis=0))
        at_a = float(diff[run.coupler_a - 1])
        order = [int(c) for c in np.argsort(-diff) if int(c) != run.coupler_a - 1]
        if order:
            c = order[0]
            out.append({"kind": "second_coupler", "coupler": c + 1,
                        "rms_difference_kN": float(diff[c]),
                        "text": f"a second instrumented coupler: at coupler {c + 1} (behind "
                                f"vehicle {c + 1}) the two explanations differ by "
                                f"{diff[c]:.0f} kN RMS ({EVIDENCE_SMOOTH_S:.0f} s means), "
                                f"{diff[c] / noise:.1f} times the record's force noise (at "
                                f"coupler {run.coupler_a}, the instrumented one: "
                                f"{at_a:.1f} kN)"})
    if sim_a.locomotive_force_n is not None and sim_a.locomotive_force_n.shape[1]:
        names = run.vehicle_type_names()
        locos = [i for i, t in enumerate(names) if run.vehicle_types[t]["kind"] == "locomotive"]
        diff = np.sqrt(np.mean((_smooth(sim_a.locomotive_force_n, width)
                                - _smooth(sim_b.locomotive_force_n, width)) ** 2,
                               axis=0)) / 1000.0
        col = int(np.argmax(diff))
        out.append({"kind": "locomotive_effort", "vehicle": locos[col] + 1,
                    "rms_difference_kN": float(diff[col]),
                    "text": f"the locomotives' own effort records: locomotive "
                            f"{locos[col] + 1}'s effort differs by {diff[col]:.0f} kN RMS "
                            f"({EVIDENCE_SMOOTH_S:.0f} s means) between the two"})
    zones = [z for z in (_zone(ext_a.parameters), _zone(ext_b.parameters)) if z]
    if zones:
        a = min(z[0] for z in zones)
        b = max(z[1] for z in zones)
        km = run.recorded["position_m"][:sim_a.time_s.size] / 1000.0
        inside = (km >= a) & (km <= b)
        if inside.any():
            v = run.recorded["speed_mps"][:km.size][inside] * 3.6
            corners = sorted({run.vehicle_types[t]["max_traction_power_W"]
                              / max(run.vehicle_types[t]["max_traction_N"], 1.0) * 3.6
                              for t in set(run.vehicle_type_names())
                              if run.vehicle_types[t]["kind"] == "locomotive"})
            corner = corners[0] if corners else math.nan
            spread = float(np.percentile(v, 95) - np.percentile(v, 5))
            out.append({"kind": "effort_against_speed", "speed_range_kmh":
                        [float(np.percentile(v, 5)), float(np.percentile(v, 95))],
                        "text": f"the effort against speed in the zone: between km {a:.2f} "
                                f"and {b:.2f} the train ran at {np.percentile(v, 5):.0f}-"
                                f"{np.percentile(v, 95):.0f} km/h (a spread of {spread:.0f} "
                                f"km/h; full traction is power-limited above {corner:.0f} "
                                "km/h). An adhesion cap does not depend on the speed, a "
                                "locomotive's effort curve does: the zone run through at "
                                "another speed, or with a notch change in it, separates "
                                "them"})
    return out
