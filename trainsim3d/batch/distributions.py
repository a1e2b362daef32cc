"""Named distributions for the random samples of a batch file (one registry).

Each entry is ``name -> (required parameters, sampler(rng, **params) -> value)``. A sample is
drawn with :class:`numpy.random.Generator`, so a seed fixes every value.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from trainsim3d.errors import InputError, unknown_name_error


def _normal(rng: np.random.Generator, *, mean: float, std: float) -> float:
    return float(rng.normal(mean, std))


def _uniform(rng: np.random.Generator, *, low: float, high: float) -> float:
    return float(rng.uniform(low, high))


def _lognormal(rng: np.random.Generator, *, mean_log: float, sigma_log: float) -> float:
    return float(rng.lognormal(mean_log, sigma_log))


def _triangular(rng: np.random.Generator, *, low: float, mode: float, high: float) -> float:
    return float(rng.triangular(low, mode, high))


def _integers(rng: np.random.Generator, *, low: int, high: int) -> int:
    """Uniform integer in [low, high] (both included), e.g. an irregularity seed."""
    return int(rng.integers(low, high, endpoint=True))


def _choice(rng: np.random.Generator, *, values: list) -> object:
    return values[int(rng.integers(0, len(values)))]


DISTRIBUTIONS: dict[str, tuple[tuple[str, ...], Callable]] = {
    "normal": (("mean", "std"), _normal),
    "uniform": (("low", "high"), _uniform),
    "lognormal": (("mean_log", "sigma_log"), _lognormal),
    "triangular": (("low", "mode", "high"), _triangular),
    "integers": (("low", "high"), _integers),
    "choice": (("values",), _choice),
}


def check_distribution(spec: Mapping, *, where: str) -> dict:
    """Validate ``{distribution = NAME, <parameters>}``; return it as a plain dict."""
    name = spec.get("distribution")
    if name not in DISTRIBUTIONS:
        raise unknown_name_error("distribution", str(name), DISTRIBUTIONS, where=where)
    required, _ = DISTRIBUTIONS[name]
    given = {k: v for k, v in spec.items() if k != "distribution"}
    missing = [k for k in required if k not in given]
    extra = [k for k in given if k not in required]
    if missing or extra:
        raise InputError(f"{where}: distribution '{name}' takes {', '.join(required)}; "
                         f"missing {missing or 'none'}, unknown {extra or 'none'}")
    if name == "choice":
        if not isinstance(given["values"], list) or not given["values"]:
            raise InputError(f"{where}: 'values' must be a non-empty list")
        return {"distribution": name, **given}
    for key in required:
        value = given[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{where}: '{key}' must be a number, got {value!r}")
    if name == "normal" and given["std"] < 0 or name == "lognormal" and given["sigma_log"] < 0:
        raise InputError(f"{where}: the spread must not be negative")
    if name in ("uniform", "integers") and given["high"] < given["low"]:
        raise InputError(f"{where}: high < low")
    if name == "triangular" and not given["low"] <= given["mode"] <= given["high"]:
        raise InputError(f"{where}: expected low <= mode <= high")
    return {"distribution": name, **given}


def draw(spec: Mapping, rng: np.random.Generator) -> object:
    """One value from a checked distribution spec."""
    params = {k: v for k, v in spec.items() if k != "distribution"}
    return DISTRIBUTIONS[spec["distribution"]][1](rng, **params)
