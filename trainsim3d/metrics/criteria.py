"""Limits of the running-safety standards, as named criteria judged against a run's metrics.

Each :class:`Limit` carries its value, the metric it bounds, how that metric is evaluated (raw
peak, 2 m sliding mean, 50 ms window), its source, and whether the value was confirmed against
the standard's text (``confirmed``) or is the commonly quoted value, not checked against the
text available to the project (``recalled``). Reports print the status beside each verdict:
a verdict against a recalled limit is an engineering indication, not a certification.

Registry: :data:`CRITERIA` (name -> :class:`Criterion`); :func:`evaluate` judges the
``metrics.json`` wheel entries (:func:`trainsim3d.metrics.wheels.wheel_maxima`).

References
----------
EN_14363
GB_T_5599
AAR_MSRP, Section C, M-1001, Chapter XI.
CFR_49_213, section 213.333.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass

from trainsim3d.errors import unknown_name_error

STATUSES = ("confirmed", "recalled")


@dataclass(frozen=True)
class Limit:
    """One limit: ``metric`` (a key of the wheel entries) must stay ``<=`` (or ``>=``) value."""

    metric: str
    value: float
    evaluation: str
    source: str
    status: str = "recalled"
    upper: bool = True

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"limit status '{self.status}'; valid: {', '.join(STATUSES)}")


@dataclass(frozen=True)
class Criterion:
    """A named standard with its limits."""

    name: str
    title: str
    limits: tuple[Limit, ...]


@dataclass(frozen=True)
class Verdict:
    """The judgement of one limit on one run (``value`` is the worst wheel's)."""

    name: str
    metric: str
    source: str
    status: str
    limit: float
    value: float | None
    where: str
    passed: bool | None

    def as_dict(self) -> dict:
        d = asdict(self)
        d["pass"] = d.pop("passed")
        return d


CRITERIA: dict[str, Criterion] = {
    "EN14363": Criterion("EN14363", "EN 14363:2016 (freight wagons, R >= 250 m)", (
        Limit("max_derailment_coefficient_2m", 0.8, "2 m sliding mean of Y/Q",
              "EN 14363:2016, limit of (Y/Q) for curves of R >= 250 m"),
    )),
    "GB/T5599-2019": Criterion("GB/T5599-2019", "GB/T 5599-2019", (
        Limit("max_derailment_coefficient", 0.8, "peak Y/Q",
              "GB/T 5599-2019 derailment coefficient (value as commonly quoted)"),
        Limit("max_unloading_rate", 0.65, "peak dQ/Qbar",
              "GB/T 5599-2019 wheel unloading rate, sustained (0.80 for short events)"),
    )),
    "AAR-M1001-XI": Criterion("AAR-M1001-XI", "AAR M-1001 Chapter XI", (
        Limit("max_derailment_coefficient_50ms", 1.0, "50 ms window of single-wheel L/V",
              "AAR M-1001 Chapter XI, single wheel L/V"),
    )),
    "49CFR213.333": Criterion("49CFR213.333", "49 CFR 213.333 (vehicle/track interaction)", (
        Limit("max_unloading_rate", 0.9, "single wheel vertical load ratio >= 0.10, as dQ/Qbar",
              "49 CFR 213.333 table, single wheel vertical load ratio (value as recalled)"),
    )),
}


def criterion(name: str) -> Criterion:
    """The registered criterion *name* (closest-name error otherwise)."""
    if name not in CRITERIA:
        raise unknown_name_error("criterion", name, CRITERIA)
    return CRITERIA[name]


def evaluate(names: Sequence[str], wheels: Sequence[Mapping]) -> list[Verdict]:
    """Judge each limit of the named criteria on the worst wheel that has the metric.

    A limit whose metric no wheel entry carries (say a 50 ms window of a run sampled at 0.1 s)
    gives ``value = None`` and ``passed = None``: not judged, never silently passed.
    """
    verdicts = []
    for name in names:
        crit = criterion(name)
        for lim in crit.limits:
            have = [w for w in wheels if w.get(lim.metric) is not None]
            if not have:
                verdicts.append(Verdict(crit.name, lim.metric, lim.source, lim.status, lim.value,
                                        None, "", None))
                continue
            pick = max if lim.upper else min
            worst = pick(have, key=lambda w: w[lim.metric])
            value = float(worst[lim.metric])
            ok = value <= lim.value if lim.upper else value >= lim.value
            where = f"v{worst['vehicle']}_ws{worst['wheelset']}_{worst['side']}"
            verdicts.append(Verdict(crit.name, lim.metric, lim.source, lim.status, lim.value,
                                    value, where, bool(ok)))
    return verdicts
