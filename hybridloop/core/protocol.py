"""Protocols: the imposed length L(t) and the stimulus, with their switching planes.

Conventions (ARCHITECTURE.md): ``L(t) = offset + amplitude·sin(omega·t)``, phase ``φ = omega·t``
in radians here (degrees only in scenario files). A pulse train is ``high`` for
``φ_A <= φ mod 2π < φ_B`` (wrapping through 2π when ``φ_A > φ_B``) and ``low`` otherwise.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .phase import TWO_PI


def wrap_phase(phi: ArrayLike) -> np.ndarray:
    """Phase reduced to [0, 2π)."""
    return np.mod(np.asarray(phi, dtype=float), TWO_PI)


def in_window(phi: ArrayLike, phi_a: float, phi_b: float) -> np.ndarray:
    """True where the phase lies in the window from φ_A (on) to φ_B (off), wrapping through 2π."""
    p, a, b = wrap_phase(phi), float(wrap_phase(phi_a)), float(wrap_phase(phi_b))
    return (p >= a) & (p < b) if a <= b else (p >= a) | (p < b)


def phase_crossings(phase: float, omega: float, t_start: float, t_stop: float) -> np.ndarray:
    """Times in [t_start, t_stop) where ωt ≡ phase (mod 2π), sorted (switching planes)."""
    p = float(wrap_phase(phase))
    k0 = np.ceil((omega * t_start - p) / TWO_PI - 1e-12)
    k1 = np.floor((omega * t_stop - p) / TWO_PI + 1e-12)
    times = (p + TWO_PI * np.arange(k0, k1 + 1)) / omega
    tol = 1e-12 * max(1.0, abs(t_stop))
    return times[(times >= t_start - tol) & (times < t_stop - tol)]


def window_bounds(phi_a: float, phi_b: float) -> tuple[float, float]:
    """(start, stop) of the window with ``start`` in [0, 2π) and ``start < stop < start + 2π``."""
    a, b = float(wrap_phase(phi_a)), float(wrap_phase(phi_b))
    return a, (b if b > a else b + TWO_PI)


class Length(abc.ABC):
    """An imposed length history. ``omega`` is the angular frequency of the cycle (or None)."""

    omega: float | None

    @abc.abstractmethod
    def __call__(self, t: ArrayLike) -> np.ndarray:
        """L(t)."""

    @abc.abstractmethod
    def velocity(self, t: ArrayLike) -> np.ndarray:
        """dL/dt."""

    @property
    def period(self) -> float | None:
        return None if not self.omega else TWO_PI / self.omega


@dataclass(frozen=True)
class SineLength(Length):
    amplitude: float
    omega: float
    offset: float = 0.0

    def __call__(self, t: ArrayLike) -> np.ndarray:
        return self.offset + self.amplitude * np.sin(self.omega * np.asarray(t, dtype=float))

    def velocity(self, t: ArrayLike) -> np.ndarray:
        return self.amplitude * self.omega * np.cos(self.omega * np.asarray(t, dtype=float))


@dataclass(frozen=True)
class IsometricLength(Length):
    """Constant length; ``omega`` (optional) keeps a reference cycle for phase-averaging."""

    offset: float = 0.0
    omega: float | None = None

    def __call__(self, t: ArrayLike) -> np.ndarray:
        return np.full(np.shape(t), self.offset, dtype=float)

    def velocity(self, t: ArrayLike) -> np.ndarray:
        return np.zeros(np.shape(t), dtype=float)


@dataclass(frozen=True)
class SampledLength(Length):
    """Piecewise-linear length through samples; repeats with ``period`` if given."""

    times: tuple[float, ...]
    values: tuple[float, ...]
    omega: float | None = None

    def _t(self, t: ArrayLike) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return np.mod(t, self.period) if self.omega else t

    def __call__(self, t: ArrayLike) -> np.ndarray:
        return np.interp(self._t(t), self.times, self.values)

    def velocity(self, t: ArrayLike) -> np.ndarray:
        slopes = np.diff(self.values) / np.diff(self.times)
        idx = np.clip(np.searchsorted(self.times, self._t(t), side="right") - 1, 0, slopes.size - 1)
        return slopes[idx]


class Stimulus(abc.ABC):
    """A stimulus history s(t). Switching planes are the phases where it jumps."""

    @abc.abstractmethod
    def __call__(self, t: ArrayLike) -> np.ndarray:
        """s(t)."""

    def switch_times(self, t_start: float, t_stop: float) -> np.ndarray:
        """Times in (t_start, t_stop) where s jumps (sorted); none for a smooth stimulus."""
        return np.empty(0)


@dataclass(frozen=True)
class ConstantStimulus(Stimulus):
    value: float

    def __call__(self, t: ArrayLike) -> np.ndarray:
        return np.full(np.shape(t), self.value, dtype=float)


@dataclass(frozen=True)
class PulseTrain(Stimulus):
    """``high`` for φ_A <= ωt mod 2π < φ_B, ``low`` otherwise (phases in radians)."""

    high: float
    low: float
    phi_on: float
    phi_off: float
    omega: float

    def __call__(self, t: ArrayLike) -> np.ndarray:
        on = in_window(self.omega * np.asarray(t, dtype=float), self.phi_on, self.phi_off)
        return np.where(on, self.high, self.low)

    def switch_times(self, t_start: float, t_stop: float) -> np.ndarray:
        times = np.sort(np.concatenate([phase_crossings(phi, self.omega, t_start, t_stop)
                                        for phi in (self.phi_on, self.phi_off)]))
        return times[times > t_start]  # open interval: a switch at t_start has happened


@dataclass(frozen=True)
class SpikeTrain(Stimulus):
    """Impulses at ``first_phase + k·interval`` each cycle (count spikes); s(t) is 1 at a spike
    sample's nearest step and 0 elsewhere only for display: models take ``spike_times``."""

    first_phase: float
    count: int
    interval: float
    omega: float

    def spike_times(self, t_start: float, t_stop: float) -> np.ndarray:
        period = TWO_PI / self.omega
        first = float(wrap_phase(self.first_phase)) / self.omega
        base = first + self.interval * np.arange(self.count)
        k = np.arange(np.floor(t_start / period) - 1, np.ceil(t_stop / period) + 1)
        times = np.sort((base[None, :] + period * k[:, None]).ravel())
        return times[(times >= t_start) & (times < t_stop)]

    def __call__(self, t: ArrayLike) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        out = np.zeros(t.shape)
        if t.size > 1:
            dt = float(np.median(np.diff(t)))
            for s in self.spike_times(float(t.min()) - dt, float(t.max()) + dt):
                out[np.abs(t - s) <= 0.5 * dt] = 1.0
        return out


@dataclass(frozen=True)
class SampledStimulus(Stimulus):
    times: tuple[float, ...]
    values: tuple[float, ...]
    omega: float | None = None

    def __call__(self, t: ArrayLike) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        if self.omega:
            t = np.mod(t, TWO_PI / self.omega)
        return np.interp(t, self.times, self.values)
