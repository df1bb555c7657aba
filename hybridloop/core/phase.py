"""The phase convention: φ = ωt of the length cycle, in radians inside the package.

Phase 0 is the rest length while lengthening (``L = offset + ΔL sin φ``); scenario files
give phases in degrees. Loops and compared curves live on the uniform grid
``phase_grid(n)`` = 2π·k/n, k = 0 … n−1 (no repeated endpoint).
"""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * np.pi


def phase_grid(n: int) -> np.ndarray:
    """The ``n`` phases 2π·k/n, k = 0 … n−1."""
    return TWO_PI * np.arange(n) / n


def step_count(duration: float, dt: float) -> int:
    """Steps of ``dt`` to reach ``duration`` (the last one may overshoot by < dt; a
    relative 1e-9 of slack so that 1.0 / 0.1 is 10 steps, not 11)."""
    return int(math.ceil(duration / dt - 1e-9))


def sample_count(t_stop: float, dt: float) -> int:
    """Samples ``0, dt, 2dt, …`` up to the first at or past ``t_stop``."""
    return step_count(t_stop, dt) + 1


def steps_for(duration: float, dt: float) -> int:
    """Equal steps no longer than ``dt`` covering ``duration`` (shared by every integrator)."""
    return max(1, step_count(duration, dt))
