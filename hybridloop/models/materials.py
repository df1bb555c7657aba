"""Tunable linear materials of Figs 2–3: idealized elements, sheared ellipses, Maxwell moduli.

A tunable material has two rheological states, A (stimulated) and B (unstimulated). The
stimulus ``s`` selects them: ``F = s·F_A + (1 − s)·F_B``, so s = 1 is state A, s = 0 is
state B and a pulse train between 1 and 0 switches instantaneously (eq. 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..core.phase import sample_count
from ..core.progress import QUIET, Progress
from ..core.protocol import Length, SineLength, Stimulus
from ..core.trace import Trace
from ..loops.basis import EllipticBasis
from .base import Model


@dataclass(frozen=True)
class ElementState:
    """Hookean spring (stiffness, neutral length) ∥ Newtonian damper ∥ ideal force generator.

    ``F = stiffness·(L − neutral_length) + viscosity·dL/dt + force``: positive (contractile)
    when the spring is stretched, when lengthening against the damper, and for the generator.
    """

    stiffness: float = 0.0
    neutral_length: float = 0.0
    viscosity: float = 0.0
    force: float = 0.0

    def response(self, length: ArrayLike, velocity: ArrayLike) -> np.ndarray:
        L = np.asarray(length, dtype=float)
        return (self.stiffness * (L - self.neutral_length)
                + self.viscosity * np.asarray(velocity, dtype=float) + self.force)

    def basis(self, length: SineLength) -> EllipticBasis:
        """The sheared ellipse of this state under a sinusoid: E′ = k, E″ = cω."""
        return EllipticBasis(self.force + self.stiffness * (length.offset - self.neutral_length),
                             self.stiffness, self.viscosity * length.omega, length.amplitude)


@dataclass(frozen=True)
class LinearState:
    """Linear viscoelastic state given by its moduli at the protocol's frequency (eq. 2)."""

    force: float = 0.0
    storage: float = 0.0
    loss: float = 0.0

    def basis(self, length: SineLength) -> EllipticBasis:
        return EllipticBasis(self.force, self.storage, self.loss, length.amplitude)


@dataclass(frozen=True)
class TunableMaterial(Model):
    """Two states A and B mixed by the stimulus: ``F = s F_A + (1 − s) F_B``."""

    A: ElementState | LinearState
    B: ElementState | LinearState

    def state_force(self, state, length: Length, t: np.ndarray) -> np.ndarray:
        if isinstance(state, ElementState):
            return state.response(length(t), length.velocity(t))
        if not isinstance(length, SineLength):
            raise ValueError("a state given by moduli needs a sinusoidal length")
        return state.basis(length).force(length.omega * t)

    def simulate(self, length: Length, stimulus: Stimulus, *, t_stop: float, dt: float,
                 seed: int = 0, progress: Progress = QUIET) -> Trace:
        t = dt * np.arange(sample_count(t_stop, dt))  # reaches t_stop
        s = stimulus(t)
        force = s * self.state_force(self.A, length, t) + (1 - s) * self.state_force(
            self.B, length, t)
        return Trace(t, length(t), s, force)

    def bases(self, length: SineLength) -> tuple[EllipticBasis, EllipticBasis]:
        return self.A.basis(length), self.B.basis(length)


def element_model(scenario) -> TunableMaterial:
    m = scenario["model"]
    return TunableMaterial(ElementState(**m["A"]), ElementState(**m["B"]))


def linear_model(scenario) -> TunableMaterial:
    m = scenario["model"]
    return TunableMaterial(LinearState(**m["A"]), LinearState(**m["B"]))


def maxwell_moduli(omega: ArrayLike, stiffness: float = 1.0,
                   viscosity: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Storage and loss moduli of a spring k in series with a dashpot c.

    With τ = c/k: ``E′ = k ω²τ²/(1 + ω²τ²)``, ``E″ = k ωτ/(1 + ω²τ²)``; for k = c = 1 these
    are the Methods B expressions ω²/(ω²+1) and ω/(ω²+1).
    """
    wt = np.asarray(omega, dtype=float) * viscosity / stiffness
    return stiffness * wt**2 / (1 + wt**2), stiffness * wt / (1 + wt**2)


def nyquist_frequencies(count: int, stiffness: float = 1.0, viscosity: float = 1.0) -> np.ndarray:
    """Frequencies whose Maxwell moduli are evenly spread on the Nyquist semicircle.

    (E′, E″)/k lies on the circle of centre (½, 0) and radius ½ at polar angle
    θ = π − 2 arctan(ωτ) about its centre; evenly spaced θ in (0, π), ends excluded,
    give ωτ = tan(ψ) with ψ evenly spaced in (0, π/2).
    """
    psi = np.pi / 2 * np.arange(1, count + 1) / (count + 1)
    return np.tan(psi) * stiffness / viscosity
