"""Activation from an isometric twitch (Methods C): fit, superposition, periodicity, saturation.

The twitch to one impulse at t = 0 is ``a1(t) = c·s^k·exp(−s/τ)`` with ``s = t − latency``
(zero before the latency). A pulse train gives the linear superposition
``a*(t) = Σ_j a1(t − t_j)``. Under steady cycling of period T the activation must be
periodic; two constructions are offered:

* ``"offset"`` (the paper's step 3): take one train's ``a*`` (no earlier cycles), find the
  shift δ with ``a*(δ) = a*(T + δ)`` and use ``a(t) = a*(t + δ)`` on one period. This also
  moves the activation δ earlier relative to the spikes;
* ``"sum"``: the exact periodic response, adding the tails of every earlier cycle,
  ``a(t) = Σ_{m ≥ 0} Σ_j a1(t − t_j + mT)``.

Responses of a set of protocols are scaled by one common maximum so that a two-pulse train
is weaker than a six-pulse one. A saturating summation ``g(s) = (1 − e^{−λs})/(1 − e^{−λ})``
(λ > 0; λ → 0 is linear) may be applied to the normalised linear sum s ∈ [0, 1].
Time units are the caller's (the paper's constants are in ms; recordings use s).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

METHODS = ("offset", "sum")


@dataclass(frozen=True)
class Twitch:
    """``a1(t) = c·(t − latency)^k·exp(−(t − latency)/tau)`` for t > latency, else 0."""

    c: float
    k: float
    tau: float
    latency: float = 0.0

    def __call__(self, t: ArrayLike) -> np.ndarray:
        s = np.asarray(t, dtype=float) - self.latency
        pos = np.where(s > 0, s, 1.0)
        return np.where(s > 0, self.c * pos**self.k * np.exp(-pos / self.tau), 0.0)

    @property
    def peak_time(self) -> float:
        return self.latency + self.k * self.tau

    @property
    def peak(self) -> float:
        return float(self.c * (self.k * self.tau) ** self.k * np.exp(-self.k))

    def normalized(self) -> Twitch:
        """The same shape scaled to a peak of 1."""
        return Twitch(self.c / self.peak, self.k, self.tau, self.latency)

    def rescaled_time(self, factor: float) -> Twitch:
        """The twitch in a time unit ``factor`` times larger (ms → s: factor 1e-3)."""
        return Twitch(self.c / factor**self.k, self.k, self.tau * factor,
                      self.latency * factor)


@dataclass(frozen=True)
class TwitchFit:
    """A fitted twitch: ``twitch`` (peak 1, time in s from the stimulus), the force
    ``baseline`` and ``amplitude`` (peak − baseline), and the RMS misfit relative to the peak."""

    twitch: Twitch
    baseline: float
    amplitude: float
    t_stim: float
    rms: float
    samples: tuple[np.ndarray, np.ndarray] | None = None  # (time from stimulus, scaled force)


def fit_twitch(time: ArrayLike, force: ArrayLike, t_stim: float, *, latency: bool = False,
               window: float | None = None) -> TwitchFit:
    """Least-squares fit of ``c·s^k·e^(−s/τ)`` to the twitch after a stimulus at ``t_stim``.

    The baseline is the mean force before the stimulus; the fit uses the normalised force
    ``(F − baseline)/(peak − baseline)`` from the stimulus to ``t_stim + window`` (default:
    to the end). ``latency=True`` also fits a delay before the rise.
    """
    from scipy.optimize import least_squares

    t = np.asarray(time, dtype=float)
    F = np.asarray(force, dtype=float)
    before = t < t_stim
    baseline = float(F[before].mean()) if before.any() else float(F[0])
    use = (t >= t_stim) & (t <= (t_stim + window if window else np.inf))
    s, y = t[use] - t_stim, F[use] - baseline
    amplitude = float(y.max())
    if not amplitude > 0:
        raise ValueError("the force does not rise above its pre-stimulus baseline")
    y = y / amplitude
    t_peak = max(float(s[np.argmax(y)]), 1e-12)

    def model(p: np.ndarray) -> np.ndarray:
        h, k, tau = np.exp(p[:3])
        lag = p[3] if latency else 0.0
        u = np.clip(s - lag, 0.0, None) / (k * tau)
        return h * np.where(u > 0, u ** k * np.exp(k * (1.0 - u)), 0.0)

    p0 = [0.0, np.log(3.0), np.log(t_peak / 3.0)] + ([0.0] if latency else [])
    lo = [-np.inf] * 3 + ([0.0] if latency else [])
    hi = [np.inf] * 3 + ([t_peak] if latency else [])
    if latency:
        p0[3] = 0.1 * t_peak
    res = least_squares(lambda p: model(p) - y, p0, bounds=(lo, hi), x_scale="jac")
    h, k, tau = np.exp(res.x[:3])
    lag = float(res.x[3]) if latency else 0.0
    twitch = Twitch(float(h * np.exp(k) / (k * tau) ** k), float(k), float(tau), lag)
    return TwitchFit(twitch, baseline, amplitude, float(t_stim),
                     float(np.sqrt(np.mean(res.fun**2))), (s, y))


def fit_recording(recording, *, latency: bool = False) -> TwitchFit:
    """Fit the twitch of an isometric ``Recording`` (stimulus at its first Stim sample;
    the checks of ``data.isometric.isometric_timing``: a stimulus, a fixed length)."""
    from ..data.isometric import isometric_timing

    timing = isometric_timing(recording, rise=(), relax=())
    return fit_twitch(recording.time, recording.force, timing["stimulus_time"],
                      latency=latency)


def superpose(twitch: Twitch, spikes: ArrayLike, t: ArrayLike) -> np.ndarray:
    """Linear superposition ``Σ_j a1(t − t_j)`` of one twitch per spike."""
    t = np.asarray(t, dtype=float)
    return sum((twitch(t - s) for s in np.atleast_1d(spikes)), np.zeros_like(t))


def offset_shift(twitch: Twitch, spikes: ArrayLike, period: float) -> float:
    """The paper's δ: the root of ``a*(δ) = a*(T + δ)`` for one train, times from its first
    spike, searched between 0 and the train's last spike plus one twitch rise."""
    rel = np.sort(np.atleast_1d(np.asarray(spikes, dtype=float)))
    return _offset_shift(twitch, tuple(np.round(rel - rel[0], 15)), float(period))


@functools.lru_cache(maxsize=256)
def _offset_shift(twitch: Twitch, rel: tuple[float, ...], period: float) -> float:
    from scipy.optimize import brentq

    def gap(d):
        return superpose(twitch, rel, d) - superpose(twitch, rel, period + np.asarray(d))

    grid = np.linspace(0.0, min(rel[-1] + twitch.peak_time, period), 400)
    vals = gap(grid)
    if vals[0] == 0.0:
        return 0.0
    change = np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))
    if change.size == 0:
        raise ValueError("no shift δ with a*(δ) = a*(T + δ): the twitch outlasts the period; "
                         "use the exact periodic sum instead")
    i = int(change[0])
    return float(brentq(lambda d: float(gap(d)), grid[i], grid[i + 1],
                        xtol=1e-14 * max(period, 1.0)))


def periodic_response(twitch: Twitch, spikes: ArrayLike, period: float, t: ArrayLike,
                      method: str = "sum") -> np.ndarray:
    """Un-normalised periodic response to ``spikes`` (times within one cycle) at cycle
    times ``t`` (any real values; the response has period ``period``)."""
    t = np.mod(np.asarray(t, dtype=float), period)
    spikes = np.sort(np.atleast_1d(np.asarray(spikes, dtype=float)))
    if method == "offset":
        delta = offset_shift(twitch, spikes, period)
        return superpose(twitch, spikes - spikes[0], np.mod(t - spikes[0], period) + delta)
    if method != "sum":
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    spikes = np.mod(spikes, period)
    total = superpose(twitch, spikes, t)
    scale = max(float(np.max(total)), twitch.peak)
    for m in range(1, 100_000):  # tails of earlier cycles until they no longer count
        tail = superpose(twitch, spikes, t + m * period)
        total = total + tail
        if m * period > twitch.peak_time + (spikes[-1] - spikes[0]) and (
                float(np.max(tail)) < 1e-15 * scale):
            break
    return total


def activations(twitch: Twitch, spike_sets: list[ArrayLike], period: float, t: ArrayLike,
                method: str = "sum", saturation: float = 0.0) -> list[np.ndarray]:
    """Periodic activations of several protocols on cycle times ``t``, scaled by their
    common maximum to [0, 1], then passed through the saturating summation (λ = saturation)."""
    responses = [periodic_response(twitch, s, period, t, method) for s in spike_sets]
    top = max(float(np.max(r)) for r in responses)
    if not top > 0:
        raise ValueError("the activations are zero everywhere")
    return [saturate(r / top, saturation) for r in responses]


def saturate(s: ArrayLike, lam: float) -> np.ndarray:
    """``(1 − e^{−λs})/(1 − e^{−λ})``: 0 → 0, 1 → 1, concave for λ > 0, linear as λ → 0."""
    s = np.asarray(s, dtype=float)
    if lam < 1e-8:
        return s.copy()
    return -np.expm1(-lam * s) / -np.expm1(-lam)
