"""Tunable linear viscoelastic bodies as switched systems: Maxwell, standard linear solid, M arms.

A state is an ideal force generator ``F_0`` in parallel with a spring ``k_∞`` (neutral
length ``L_0``) and ``M`` Maxwell arms (spring ``k_i`` in series with a dashpot ``c_i``).
The internal state is the dashpot extensions ``e_i``::

    de_i/dt = r_i (L − L_0 − e_i),  r_i = k_i/c_i
    F = F_0 + k_∞ (L − L_0) + Σ k_i (L − L_0 − e_i)

(tension positive, so stretching the springs gives a contractile force: ARCHITECTURE.md's
sign). ``M = 1, k_∞ = 0`` is the paper's tunable Maxwell body ∥ ideal force generator
(Fig 3c); ``M = 1, k_∞ > 0`` is the standard linear solid.

Closed forms used by tests and the bench:
- moduli at frequency ω, with τ_i = c_i/k_i: ``E′ = k_∞ + Σ k_i ω²τ_i²/(1 + ω²τ_i²)``,
  ``E″ = Σ k_i ωτ_i/(1 + ω²τ_i²)``;
- the Floquet multipliers of a cycle with identity jumps (dashpot extensions continuous):
  the equations are diagonal and linear with piecewise-constant coefficients, so
  ``μ_i = exp(−∮ r_i(t) dt) = exp(−(r_i^A t_A + r_i^B t_B))``, with ``t_A`` the time in state A.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..core.errors import HybridloopError
from ..core.progress import QUIET, Progress
from ..core.protocol import Length, PulseTrain, SineLength, Stimulus, window_bounds
from ..core.trace import Trace
from ..loops.basis import EllipticBasis
from ..switched.batch import simulate_system
from ..switched.modes import LinearMode
from ..switched.system import SwitchedSystem, system_for_stimulus
from .base import SwitchedModel


@dataclass(frozen=True)
class MaxwellArm:
    stiffness: float
    viscosity: float

    @property
    def rate(self) -> float:
        """r = k/c, the arm's relaxation rate."""
        return self.stiffness / self.viscosity


@dataclass(frozen=True)
class ViscoelasticState:
    """Ideal force + parallel spring + Maxwell arms: one rheological state."""

    force: float = 0.0
    stiffness: float = 0.0
    arms: tuple[MaxwellArm, ...] = ()
    neutral_length: float = 0.0

    def moduli(self, omega: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """(E′, E″) at ``omega``: the closed form above."""
        w = np.asarray(omega, dtype=float)
        storage, loss = np.full(w.shape, self.stiffness), np.zeros(w.shape)
        for arm in self.arms:
            if arm.stiffness == 0.0:  # a slack arm carries no force
                continue
            wt = w * arm.viscosity / arm.stiffness
            storage = storage + arm.stiffness * wt**2 / (1 + wt**2)
            loss = loss + arm.stiffness * wt / (1 + wt**2)
        return storage, loss

    def basis(self, length: SineLength) -> EllipticBasis:
        """The steady loop under ``length``: ``F = f0 + ΔL (E′ sin ωt + E″ cos ωt)``."""
        storage, loss = self.moduli(length.omega)
        f0 = self.force + self.stiffness * (length.offset - self.neutral_length)
        return EllipticBasis(float(f0), float(storage), float(loss), length.amplitude)

    def mode(self, name: str) -> LinearMode:
        """The linear mode ``de/dt = A e + B [1, L, v]``, ``F = C·e + D·[1, L, v]``."""
        r = np.array([a.rate for a in self.arms])
        k = np.array([a.stiffness for a in self.arms])
        L0 = self.neutral_length
        A = -np.diag(r)
        B = np.stack([-r * L0, r, np.zeros_like(r)], axis=1)
        D = [self.force - (self.stiffness + k.sum()) * L0, self.stiffness + k.sum(), 0.0]
        return LinearMode(name, A, B, -k, D)

    def rest_state(self, L: float) -> np.ndarray:
        """Springs unstretched at length ``L``: ``e_i = L − L_0``."""
        return np.full(len(self.arms), L - self.neutral_length)

    def mix(self, other: ViscoelasticState, s: float) -> ViscoelasticState:
        """``other + s (self − other)``, arm by arm: the state at stimulus level ``s``."""
        if len(self.arms) != len(other.arms):
            raise HybridloopError("states A and B need the same number of Maxwell arms")

        def lerp(a: float, b: float) -> float:
            return b + s * (a - b)

        arms = tuple(MaxwellArm(lerp(a.stiffness, b.stiffness), lerp(a.viscosity, b.viscosity))
                     for a, b in zip(self.arms, other.arms, strict=True))
        if any(a.viscosity <= 0 or a.stiffness < 0 for a in arms):
            raise HybridloopError(f"stimulus level {s:g} gives a non-positive viscosity or a "
                                  "negative stiffness")
        return ViscoelasticState(lerp(self.force, other.force),
                                 lerp(self.stiffness, other.stiffness), arms,
                                 lerp(self.neutral_length, other.neutral_length))


def maxwell_state(force: float, stiffness: float, viscosity: float,
                  neutral_length: float = 0.0) -> ViscoelasticState:
    """Ideal force generator ∥ one Maxwell body (spring and dashpot in series)."""
    return ViscoelasticState(force, 0.0, (MaxwellArm(stiffness, viscosity),), neutral_length)


@dataclass(frozen=True)
class ViscoelasticModel(SwitchedModel):
    """Two states switched by the stimulus; ``jump`` "identity" (physical) or "projection".

    With "identity" the dashpot extensions are continuous at the switches; with
    "projection" they land on the target state's periodic orbit, which is the paper's
    instantaneous splice. A stimulus level ``s`` selects ``B + s (A − B)``: a pulse train
    from 1 to 0 switches between the tables A and B. Initial state: the springs unstretched.
    """

    A: ViscoelasticState
    B: ViscoelasticState
    jump: str = "identity"
    arch: str | None = None

    def state(self, s: float) -> ViscoelasticState:
        return self.A.mix(self.B, s)

    def system(self, length: Length, stimulus: Stimulus) -> SwitchedSystem:
        return system_for_stimulus(lambda s, name: self.state(s).mode(name), length, stimulus,
                                   self.jump)

    def initial_state(self, system: SwitchedSystem, t0: float = 0.0) -> np.ndarray:
        return self.B.rest_state(float(system.length(t0)))

    def bases(self, length: SineLength) -> tuple[EllipticBasis, EllipticBasis]:
        return self.A.basis(length), self.B.basis(length)

    def level_bases(self, length: SineLength, high: float, low: float
                    ) -> tuple[EllipticBasis, EllipticBasis]:
        """Exact ellipses of the states at the two levels."""
        return self.state(high).basis(length), self.state(low).basis(length)

    def simulate(self, length: Length, stimulus: Stimulus, *, t_stop: float, dt: float,
                 seed: int = 0, progress: Progress = QUIET) -> Trace:
        """Deterministic (``seed`` unused); extras: dashpot extensions and the mode (1 = A)."""
        system = self.system(length, stimulus)
        x0 = self.initial_state(system)
        t, force, states, mode = simulate_system(system, x0, t_stop, dt, arch=self.arch)
        extra = {f"dashpot_{i + 1}": states[:, i] for i in range(states.shape[1])}
        extra["mode_A"] = (mode == "A").astype(float)
        return Trace(t, length(t), stimulus(t), force, extra)

    def multipliers(self, stimulus: PulseTrain) -> np.ndarray:
        """Closed-form Floquet multipliers of a pulse-train cycle (identity jumps)."""
        if self.jump == "projection":
            return np.zeros(len(self.A.arms))
        start, stop = window_bounds(stimulus.phi_on, stimulus.phi_off)
        t_a = (stop - start) / stimulus.omega
        t_b = 2 * np.pi / stimulus.omega - t_a
        a, b = self.state(stimulus.high), self.state(stimulus.low)
        return np.array([np.exp(-(arm_a.rate * t_a + arm_b.rate * t_b))
                         for arm_a, arm_b in zip(a.arms, b.arms, strict=True)])


def exact_cycle_work(model: ViscoelasticModel, length: SineLength, stimulus: PulseTrain,
                     nodes: int = 24, panels: int = 16) -> float:
    """Net work of the periodic orbit from the exact piecewise solution (identity jumps).

    In each state the extensions are ``e = e_p(t) + (e(t_a) − e_p(t_a)) e^{−r (t − t_a)}`` with
    the periodic particular solution ``e_p = L̄ − L_0 + ΔL (r² sin ωt − rω cos ωt)/(r² + ω²)``;
    the cycle map is affine, its fixed point is solved exactly and ``W = −∮F v dt`` is
    integrated by composite Gauss–Legendre quadrature of the exact force (round-off level).
    """
    if model.jump != "identity":
        raise HybridloopError("exact_cycle_work covers identity jumps (projection: use eq. 9)")
    w, T = length.omega, 2 * np.pi / length.omega
    start, stop = window_bounds(stimulus.phi_on, stimulus.phi_off)
    t_on, t_off = start / w, stop / w
    pieces = [(t_on, t_off, model.state(stimulus.high)), (t_off, t_on + T, model.state(
        stimulus.low))]

    def particular(state: ViscoelasticState, arm: MaxwellArm, t):
        r = arm.rate
        base = length.offset - state.neutral_length
        return base + length.amplitude * (r * r * np.sin(w * t) - r * w * np.cos(w * t)) / (
            r * r + w * w)

    def evolve(state, arm, e0, ta, t):
        return particular(state, arm, t) + (e0 - particular(state, arm, ta)) * np.exp(
            -arm.rate * (t - ta))

    n_arms = len(model.A.arms)
    e_start = np.zeros(n_arms)
    for i in range(n_arms):  # the affine cycle map e -> a e + b, solved for its fixed point
        def cycle(e0, i=i):
            e = e0
            for ta, tb, state in pieces:
                e = evolve(state, state.arms[i], e, ta, tb)
            return e

        b = cycle(0.0)
        a = cycle(1.0) - b
        e_start[i] = b / (1 - a)
    return _quadrature_work(length, pieces, evolve, e_start, nodes, panels)


def _quadrature_work(length: SineLength, pieces, evolve, e_start: np.ndarray, nodes: int,
                     panels: int) -> float:
    """``−∮F v dt`` over the pieces (t_a, t_b, state) by composite Gauss–Legendre."""
    x_gl, w_gl = np.polynomial.legendre.leggauss(nodes)
    work, e = 0.0, e_start
    for ta, tb, state in pieces:
        edges = np.linspace(ta, tb, panels + 1)
        t = (0.5 * (edges[1:] - edges[:-1])[:, None] * (x_gl[None, :] + 1) + edges[:-1, None])
        wq = 0.5 * (edges[1:] - edges[:-1])[:, None] * w_gl[None, :]
        L, v = length(t), length.velocity(t)
        F = state.force + state.stiffness * (L - state.neutral_length)
        for i, arm in enumerate(state.arms):
            F = F + arm.stiffness * (L - state.neutral_length - evolve(state, arm, e[i], ta, t))
        work -= float(np.sum(wq * F * v))
        e = np.array([evolve(state, arm, e[i], ta, tb) for i, arm in enumerate(state.arms)])
    return work



def maxwell_model(scenario) -> ViscoelasticModel:
    """Factory of ``[model] type = "maxwell"``."""
    m = scenario["model"]
    states = [maxwell_state(m[w]["force"], m[w]["stiffness"], m[w]["viscosity"],
                            m[w]["neutral_length"]) for w in ("A", "B")]
    return ViscoelasticModel(*states, jump=m["jump"], arch=scenario.taichi_arch)


def sls_model(scenario) -> ViscoelasticModel:
    """Factory of ``[model] type = "sls"``."""
    m = scenario["model"]
    states = [ViscoelasticState(m[w]["force"], m[w]["stiffness"],
                                tuple(MaxwellArm(k, c) for k, c in zip(
                                    m[w]["arm_stiffness"], m[w]["arm_viscosity"], strict=True)),
                                m[w]["neutral_length"]) for w in ("A", "B")]
    return ViscoelasticModel(*states, jump=m["jump"], arch=scenario.taichi_arch)
