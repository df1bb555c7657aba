"""Basis loops: the force-length loop of a material held at one fixed stimulus.

Every basis loop answers ``force(phase)`` for the length ``L = offset + ΔL sin φ``;
``moduli(harmonics)`` reduces it to ideal force plus storage/loss moduli.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..core import argcheck as check
from ..core.phase import TWO_PI, phase_grid
from ..core.trace import Loop
from .fourier import Moduli, fourier_moduli


class BasisLoop(abc.ABC):
    """Contract: ``force(phase)`` is 2π-periodic in the phase (radians) and ``amplitude`` is ΔL."""

    amplitude: float

    @abc.abstractmethod
    def force(self, phase: ArrayLike) -> np.ndarray:
        """Force at the given phases of the length cycle."""

    def moduli(self, harmonics: int = 1, n: int = 512) -> Moduli:
        grid = phase_grid(n)
        return fourier_moduli(grid, self.force(grid), self.amplitude, harmonics)

    def loop(self, n: int = 256, offset: float = 0.0) -> Loop:
        grid = phase_grid(n)
        return Loop(grid, offset + self.amplitude * np.sin(grid), self.force(grid))


@dataclass(frozen=True)
class EllipticBasis(BasisLoop):
    """Linear rheology: ``F = f0 + ΔL (E′ sin φ + E″ cos φ)``, a sheared ellipse."""

    f0: float
    storage: float
    loss: float
    amplitude: float = 1.0

    def __post_init__(self) -> None:
        for name in ("f0", "storage", "loss"):
            check.finite(getattr(self, name), name)
        check.finite(self.amplitude, "amplitude", nonnegative=True)

    def force(self, phase: ArrayLike) -> np.ndarray:
        phi = np.asarray(phase, dtype=float)
        return self.f0 + self.amplitude * (self.storage * np.sin(phi) + self.loss * np.cos(phi))

    def moduli(self, harmonics: int = 1, n: int = 512) -> Moduli:
        """Exact: the first harmonic only."""
        zeros = np.zeros(harmonics - 1)
        return Moduli(self.f0, np.r_[self.storage, zeros], np.r_[self.loss, zeros],
                      self.amplitude)

    def parts(self, phase: ArrayLike) -> tuple[np.ndarray, np.ndarray, float]:
        """(elastic line, viscous ellipse, ideal force): the decomposition of Fig 2b."""
        phi = np.asarray(phase, dtype=float)
        return (self.amplitude * self.storage * np.sin(phi),
                self.amplitude * self.loss * np.cos(phi), self.f0)


@dataclass(frozen=True)
class HarmonicBasis(BasisLoop):
    """Non-elliptic loop: ideal force plus storage/loss moduli for harmonics 1..K."""

    f0: float
    storage: tuple[float, ...]
    loss: tuple[float, ...]
    amplitude: float = 1.0

    def force(self, phase: ArrayLike) -> np.ndarray:
        return Moduli(self.f0, self.storage, self.loss, self.amplitude).force(phase)

    @classmethod
    def from_moduli(cls, moduli: Moduli) -> HarmonicBasis:
        return cls(moduli.f0, tuple(moduli.storage), tuple(moduli.loss), moduli.amplitude)


@dataclass(frozen=True)
class SampledBasis(BasisLoop):
    """A measured cycle: force samples on phases in [0, 2π), interpolated periodically."""

    phase: tuple[float, ...]
    values: tuple[float, ...]
    amplitude: float = 1.0

    def force(self, phase: ArrayLike) -> np.ndarray:
        return np.interp(np.mod(np.asarray(phase, dtype=float), TWO_PI),
                         np.asarray(self.phase), np.asarray(self.values), period=TWO_PI)

    @classmethod
    def from_loop(cls, loop: Loop, amplitude: float) -> SampledBasis:
        return cls(tuple(loop.phase), tuple(loop.force), amplitude)
