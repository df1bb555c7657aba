"""Argument checks of the public Python API: ``ValueError``/``TypeError`` naming the argument.

One helper per kind of check, so each public function refuses nonsense with one line
(``splice(n=1.5)``, ``pearson_r([], [])``, ``EllipticBasis(nan, ...)``) instead of
returning an empty or NaN result.
"""

from __future__ import annotations

import math
from numbers import Integral, Real
from typing import Any

import numpy as np


def count(value: Any, name: str, minimum: int = 1) -> int:
    """An integer (not a bool) >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise TypeError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value}")
    return int(value)


def finite(value: Any, name: str, *, nonnegative: bool = False) -> float:
    """A finite real number (>= 0 when ``nonnegative``)."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise TypeError(f"{name} must be a finite number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be a finite number, got {x}")
    if nonnegative and x < 0:
        raise ValueError(f"{name} must be >= 0, got {x:g}")
    return x


def finite_array(values: np.ndarray, name: str) -> np.ndarray:
    """The array itself, or a ValueError naming the first non-finite sample."""
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise ValueError(f"{name} holds a non-finite sample ({values.flat[bad[0]]}) at index "
                         f"{int(bad[0])}")
    return values


def nonempty(values: np.ndarray, name: str) -> np.ndarray:
    if values.size == 0:
        raise ValueError(f"{name} is empty")
    return values


def overrides(value: Any) -> list[str]:
    """``load_scenario``'s overrides: a list (or tuple) of ``KEY=VALUE`` strings, or None."""
    if value is None:
        return []
    if isinstance(value, str) or not isinstance(value, list | tuple):
        raise TypeError(f"overrides must be a list of 'KEY=VALUE' strings, got {value!r}"
                        + (f" (write [{value!r}])" if isinstance(value, str) else ""))
    for item in value:
        if not isinstance(item, str):
            raise TypeError(f"overrides must be a list of 'KEY=VALUE' strings, got an item "
                            f"{item!r}")
    return list(value)
