"""Which vehicles of a train are rebuilt in 3-D, and over which time span.

The rule of the heavy-haul train-track coupled model of VSD 2016 (section 5.3) for a mixed 1-D/3-D heavy-haul train model:

1. the maximum coupler force at wagons far from the locomotives: the focus wagon and its two
   neighbours (three 3-D wagons around the coupler) are enough; fewer (N = 1) changes the focus
   wagon's responses strongly, more (N = 5, 7) changes them little (their section 5.2);
2. the maximum at locomotives: the whole group of coupled locomotives plus the two adjacent
   wagons (one on each side of the group, or both on its one side at the train's end).

For a coupler k (joining vehicles k and k+1), the focus wagon is the one of the two whose other
coupler carries the larger peak force (the window then covers both heavily loaded couplers),
and the window grows symmetrically around it to ``count`` vehicles (odd counts are centred;
an even count adds the extra vehicle on the focus coupler's side). A window is clipped to the
train; a train shorter than the window is all 3-D.

The time span: ``lead_in_s`` before the time of the peak (so the 3-D vehicles settle from the
1-D state) to ``after_s`` beyond it, clipped to the run.

References
----------
TRAIN_TRACK_2016, sections 5.2-5.3.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass

from trainsim3d.errors import InputError

FORCE_KINDS = ("largest", "tension", "compression")


@dataclass(frozen=True)
class WindowRule:
    """How to choose a window (the scenario's ``[window]`` table).

    ``vehicles`` (1-based consist places) names the window outright; otherwise the focus is the
    coupler with the largest force of ``force`` kind, or ``focus_coupler`` if given.
    """

    force: str = "largest"
    count: int = 3
    vehicles: tuple[int, ...] = ()
    focus_coupler: int | None = None
    lead_in_s: float = 5.0
    after_s: float = 25.0
    start_s: float | None = None
    end_s: float | None = None

    def __post_init__(self) -> None:
        if self.force not in FORCE_KINDS:
            raise InputError(f"[window] force = '{self.force}' is not valid; valid: "
                             f"{', '.join(FORCE_KINDS)}")
        if not (1 <= self.count <= 50):
            raise InputError(f"[window] count = {self.count!r}; expected 1 to 50 vehicles")
        for key in ("lead_in_s", "after_s"):
            value = getattr(self, key)
            if not (math.isfinite(value) and value >= 0.0):
                raise InputError(f"[window] {key} = {value!r}; expected a time >= 0 s")
        if self.vehicles and sorted(self.vehicles) != list(range(min(self.vehicles),
                                                                  max(self.vehicles) + 1)):
            raise InputError(f"[window] vehicles = {list(self.vehicles)}: the 3-D vehicles must "
                             "be consecutive consist places")


@dataclass(frozen=True)
class Window:
    """The chosen window: 1-based consist places, the focus, the time span and why."""

    vehicles: tuple[int, ...]
    focus_coupler: int | None
    focus_vehicle: int | None
    start_s: float
    end_s: float
    peak_time_s: float | None
    reason: str

    def as_dict(self) -> dict:
        return asdict(self)


def _grow(centre: int, count: int, n: int, *, prefer: int) -> tuple[int, ...]:
    """``count`` consecutive places around ``centre`` (1-based) within 1..n."""
    count = min(count, n)
    before = (count - 1) // 2
    after = count - 1 - before
    if prefer < 0:
        before, after = after, before
    first = max(1, min(centre - before, n - count + 1))
    return tuple(range(first, first + count))


def _locomotive_group(kinds: Sequence[str], place: int) -> tuple[int, int]:
    """First and last 1-based places of the run of locomotives containing ``place``."""
    first = last = place
    while first > 1 and kinds[first - 2] == "locomotive":
        first -= 1
    while last < len(kinds) and kinds[last] == "locomotive":
        last += 1
    return first, last


def select_window(rule: WindowRule, *, vehicle_kinds: Sequence[str],
                  coupler_peak_n: Sequence[float], coupler_peak_time_s: Sequence[float],
                  run_end_s: float) -> Window:
    """Choose the 3-D vehicles and the time span from a 1-D result.

    Parameters
    ----------
    rule
        The scenario's window rule.
    vehicle_kinds
        ``"locomotive"``/``"wagon"``/... per consist place, front to rear.
    coupler_peak_n, coupler_peak_time_s
        Per coupler (k joins vehicles k and k+1, 0-based arrays), the peak force of the kind
        the rule asks for (magnitudes) and when it happened.
    run_end_s
        Duration of the 1-D run (the span is clipped to it).
    """
    n = len(vehicle_kinds)
    if n == 0:
        raise InputError("window: the train has no vehicles")
    if len(coupler_peak_n) != n - 1 or len(coupler_peak_time_s) != n - 1:
        raise InputError(f"window: {len(coupler_peak_n)} coupler peaks for a train of {n} "
                         f"vehicles; expected {n - 1}")
    peak_time = None
    focus_coupler = None
    if rule.vehicles:
        if min(rule.vehicles) < 1 or max(rule.vehicles) > n:
            raise InputError(f"[window] vehicles = {list(rule.vehicles)}: the train has "
                             f"vehicles 1 to {n}")
        vehicles = tuple(sorted(rule.vehicles))
        focus_vehicle = vehicles[len(vehicles) // 2]
        reason = f"vehicles {vehicles[0]}-{vehicles[-1]} named by the scenario"
    elif n == 1:
        vehicles, focus_vehicle = (1,), 1
        reason = "a single vehicle"
    else:
        if rule.focus_coupler is not None:
            if not (1 <= rule.focus_coupler <= n - 1):
                raise InputError(f"[window] focus_coupler = {rule.focus_coupler}: the train "
                                 f"has couplers 1 to {n - 1}")
            k = rule.focus_coupler - 1
            why = f"coupler {k + 1} named by the scenario"
        else:
            k = max(range(n - 1), key=lambda i: coupler_peak_n[i])
            why = (f"coupler {k + 1} carries the largest {rule.force if rule.force != 'largest' else 'absolute'} "
                   f"force of the 1-D pass, {coupler_peak_n[k] / 1e3:.1f} kN")
        focus_coupler = k + 1
        peak_time = float(coupler_peak_time_s[k])
        front, rear = k + 1, k + 2  # 1-based places of the two coupled vehicles
        if vehicle_kinds[front - 1] == "locomotive" or vehicle_kinds[rear - 1] == "locomotive":
            loco = front if vehicle_kinds[front - 1] == "locomotive" else rear
            first, last = _locomotive_group(vehicle_kinds, loco)
            # two adjacent wagons: one on each side, or both on the one side the group has
            before = 1 if first > 1 else 0
            after = 2 - before if last < n else 0
            if last == n:
                before = min(2, first - 1)
            vehicles = tuple(range(first - before, min(n, last + after) + 1))
            focus_vehicle = loco
            reason = (f"{why}; it is at locomotives, so the locomotive group {first}-{last} and "
                      "its adjacent wagons go 3-D")
        else:
            other_front = coupler_peak_n[k - 1] if k >= 1 else -math.inf
            other_rear = coupler_peak_n[k + 1] if k + 1 < n - 1 else -math.inf
            focus_vehicle = front if other_front >= other_rear else rear
            vehicles = _grow(focus_vehicle, rule.count, n,
                             prefer=+1 if focus_vehicle == front else -1)
            reason = (f"{why}; the focus wagon {focus_vehicle} and its neighbours "
                      f"({len(vehicles)} vehicles) go 3-D")
    if rule.start_s is not None or rule.end_s is not None:
        start = rule.start_s if rule.start_s is not None else 0.0
        end = rule.end_s if rule.end_s is not None else run_end_s
        if not (0.0 <= start < end <= run_end_s):
            raise InputError(f"[window] start_s/end_s = {start!r}/{end!r}: expected "
                             f"0 <= start_s < end_s <= {run_end_s:g} s (the 1-D run)")
    elif peak_time is not None:
        start = max(0.0, peak_time - rule.lead_in_s)
        end = min(run_end_s, peak_time + rule.after_s)
        if end <= start:
            end = min(run_end_s, start + rule.lead_in_s + rule.after_s)
    else:
        start, end = 0.0, min(run_end_s, rule.lead_in_s + rule.after_s)
    return Window(vehicles=vehicles, focus_coupler=focus_coupler, focus_vehicle=focus_vehicle,
                  start_s=float(start), end_s=float(end), peak_time_s=peak_time, reason=reason)
