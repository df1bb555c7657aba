"""Periodic steady state of a driven run, detected at a Poincaré section.

Each observable is sampled once per length cycle at a fixed phase φ_s, giving
``y_k = y((2πk + φ_s)/ω)``, k = 0, 1, .... In the periodic steady state these samples
fluctuate about a constant with the Monte Carlo noise only. The steady level μ is the mean
of the last half of the samples (m of them). The noise σ of one sample is estimated from
the whole trace over those cycles (``cycle_noise``: each cycle against its neighbours at
the same phase, at many phases), which uses thousands of samples where the section alone
has a handful, and ignores a linear drift. The transient is the smallest
k such that every later sample lies within ``z·σ·√(1 + 1/m)`` of μ; a tolerance floor
``rtol·max|y|`` lets deterministic (noise-free) models converge too.
The steady state counts as *reached* when the two quarters of the last half agree within
their own error bar (no drift left) and at least ``min_tail`` cycles follow the transient.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..core.trace import Trace


@dataclass(frozen=True)
class SteadyState:
    """Outcome of the detection: ``transient`` leading cycles to drop; ``reached`` says
    whether the samples after them look stationary; ``samples`` and ``noise`` per observable."""

    transient: int
    reached: bool
    cycles: int
    samples: dict[str, np.ndarray] = field(default_factory=dict)
    noise: dict[str, float] = field(default_factory=dict)


def section_samples(trace: Trace, omega: float, observable: str,
                    phase: float = 0.0) -> np.ndarray:
    """``y_k`` at ``t_k = (2πk + phase)/ω`` for every k with t_k inside the trace."""
    values = trace.columns().get(observable)
    if values is None:
        raise KeyError(f"the trace has no column {observable!r}")
    t_k = (2 * np.pi * np.arange(trace.n_cycles(omega) + 1) + phase) / omega
    t_k = t_k[(t_k >= trace.t[0]) & (t_k <= trace.t[-1] + 1e-12)]
    good = np.isfinite(values)
    return np.interp(t_k, trace.t[good], values[good])


def cycle_noise(trace: Trace, omega: float, observable: str, first_cycle: int,
                n_phase: int = 64) -> float:
    """σ of one sample of ``observable`` from the cycles ``first_cycle`` on.

    Each cycle is read at ``n_phase`` phases (snapped to sample times of the first cycle,
    so that a period that is a whole number of steps needs no interpolation) and compared
    with the mean of its two neighbour cycles at the same phase: ``y_c − (y_{c−1} +
    y_{c+1})/2`` has variance 1.5 σ² and is blind to a linear drift. ``nan`` with fewer
    than three cycles: two cycles cannot tell noise from drift.
    """
    values = trace.columns()[observable]
    good = np.isfinite(values)
    cycles = np.arange(first_cycle, trace.n_cycles(omega))
    if cycles.size < 3:
        return float("nan")
    period = 2 * np.pi / omega
    dt = float(np.median(np.diff(trace.t))) if trace.t.size > 1 else period
    start = cycles[0] * period
    offsets = np.unique(np.round(np.linspace(0, period, n_phase, endpoint=False) / dt) * dt)
    t0 = trace.t[0] + np.ceil((start - trace.t[0]) / dt - 1e-9) * dt - start
    rows = np.array([np.interp(t0 + offsets + c * period, trace.t[good], values[good])
                     for c in cycles])
    second = rows[1:-1] - 0.5 * (rows[:-2] + rows[2:])
    return float(np.sqrt(np.mean(second**2) / 1.5))


def steady_index(y: np.ndarray, sigma: float | None = None, z: float = 4.0,
                 rtol: float = 1e-3, min_tail: int = 3) -> tuple[int, bool, float]:
    """(transient, reached, σ) of one sequence of section samples (see the module doc).

    Without ``sigma`` the noise is estimated from the successive differences of the last
    half of ``y`` (``std(Δy)/√2``), which needs many cycles to be reliable.
    """
    y = np.asarray(y, dtype=float)
    n = y.size
    if n < 2 * min_tail:
        return n, False, float("nan")
    tail = y[n // 2:]
    m = tail.size
    if sigma is None or not np.isfinite(sigma):
        if m <= 2:  # too few cycles to estimate the noise: not steady yet
            return n, False, float("nan")
        sigma = float(np.std(np.diff(tail), ddof=1) / np.sqrt(2))
    floor = rtol * float(np.max(np.abs(y))) if np.any(y) else rtol
    band = max(z * sigma * np.sqrt(1 + 1 / m), floor)
    outside = np.flatnonzero(np.abs(y - tail.mean()) > band)
    transient = int(outside[-1] + 1) if outside.size else 0
    q = m // 2
    drift = abs(tail[:q].mean() - tail[q:].mean())
    drift_ok = drift <= max(z * sigma * np.sqrt(1 / q + 1 / (m - q)), floor)
    reached = drift_ok and n - transient >= min_tail
    return transient, bool(reached), sigma


def detect_steady(trace: Trace, omega: float,
                  observables: Sequence[str] = ("force", "attached"), *, phase: float = 0.0,
                  z: float = 4.0, rtol: float = 1e-3, min_tail: int = 3) -> SteadyState:
    """Detect the periodic steady state from the section samples of several observables
    (the transient is the largest over them; observables missing from the trace are
    skipped, ``force`` must exist)."""
    columns = trace.columns()
    names = [name for name in observables if name in columns] or ["force"]
    samples, noise, transient, reached = {}, {}, 0, True
    for name in names:
        y = section_samples(trace, omega, name, phase)
        sigma = cycle_noise(trace, omega, name, first_cycle=y.size // 2)
        k, ok, sigma = steady_index(y, sigma, z=z, rtol=rtol, min_tail=min_tail)
        samples[name], noise[name] = y, sigma
        transient, reached = max(transient, k), reached and ok
    cycles = trace.n_cycles(omega)
    transient = min(transient, cycles)
    reached = reached and cycles - transient >= min_tail
    return SteadyState(transient, reached, cycles, samples, noise)


def transient_cycles(trace: Trace, omega: float,
                     observables: Sequence[str] = ("force", "attached"), *,
                     phase: float = 0.0, z: float = 4.0, rtol: float = 1e-3,
                     min_tail: int = 3) -> int:
    """Number of leading cycles to discard as transient (``run.discard = "auto"``).

    When no steady state is detected (drift left, or fewer than ``min_tail`` cycles after
    the transient) the estimate is still returned; ``detect_steady`` tells the two apart.
    """
    return detect_steady(trace, omega, observables, phase=phase, z=z, rtol=rtol,
                         min_tail=min_tail).transient
