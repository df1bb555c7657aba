"""The Hill-type muscle model of Methods E (Todorov 2002, after Brown & Loeb) as a switched system.

Force of activation ``a``, length ``l`` (optimal lengths) and velocity ``v = dl/dt``
(optimal lengths per second, positive when lengthening)::

    F(a, l, v) = B(a, l)·F_L(l)·F_V(l, v) + F_P1(l) + B(a, l)·F_P2(l)

Two formulas are misprinted in the paper and are used here in their intended form:
``B(a, l) = 1 − exp(−(a / (0.56 N_f(l)))^{N_f(l)})`` (so ``B(0, l) = 0`` and ``B → 1`` as ``a``
grows) and ``F_P2(l) = −0.02 (exp(−18.7 (l − 0.79)) − 1)`` (zero at ``l = 0.79``).
Sign mapping: the model's ``F`` is tension and ``v`` is positive when lengthening (``F_V > 1``
for ``v > 0``), which is the project's convention (ARCHITECTURE.md: length positive
lengthening, force positive contracting), so no sign change is needed.

The activation is the output ``a = C·x + D·[1, l, v]`` of a linear internal state, one of:
- ``instant``: ``x = a`` is constant within a mode and jumps to the target mode's level at
  each switching plane (projection onto the target's periodic orbit: the paper's splice);
- ``first-order``: ``da/dt = (a_m − a)/τ_m`` in mode ``m``;
- ``twitch``: ``k + 1`` equal first-order stages ``τ dx_0/dt = −x_0``,
  ``τ dx_j/dt = x_{j−1} − x_j``, kicked by ``x_0 += g`` at each spike, so one spike gives
  ``x_k = c·t^k·e^{−t/τ}`` with ``c = g/(k! τ^k)``; ``a = a_B + (a_A − a_B)·x_k``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike

from ..core.errors import HybridloopError
from ..core.phase import phase_grid
from ..core.progress import QUIET, Progress
from ..core.protocol import Length, SineLength, SpikeTrain, Stimulus
from ..core.trace import Trace
from ..loops.basis import SampledBasis
from ..switched.batch import simulate_system
from ..switched.modes import LinearMode, OutputMap
from ..switched.system import SwitchedSystem, spike_system, system_for_stimulus
from .base import SwitchedModel

# Constants of Methods E, in one place: the Taichi kernel reads the same table.
HILL = {
    "nf0": 2.11, "nf1": 4.16, "b_scale": 0.56,
    "fl_exp": 1.93, "fl_width": 1.03, "fl_power": 1.87,
    "fv_vmax": -5.72, "fv_c0": 1.38, "fv_c1": 2.09,
    "fv_b0": 0.62, "fv_l0": -3.12, "fv_l1": 4.21, "fv_l2": -2.67,
    "p1_gain": 5.42, "p1_rest": 1.42, "p1_width": 0.052,
    "p2_gain": -0.02, "p2_rate": -18.7, "p2_rest": 0.79,
}


def n_f(l: ArrayLike) -> np.ndarray:
    """N_f(l) = 2.11 + 4.16 (1/l − 1)."""
    return HILL["nf0"] + HILL["nf1"] * (1.0 / np.asarray(l, dtype=float) - 1.0)


def recruitment(a: ArrayLike, l: ArrayLike) -> np.ndarray:
    """B(a, l) = 1 − exp(−(a / (0.56 N_f))^{N_f}) (the corrected formula; a < 0 counts as 0)."""
    nf = n_f(l)
    a = np.maximum(np.asarray(a, dtype=float), 0.0)
    return 1.0 - np.exp(-((a / (HILL["b_scale"] * nf)) ** nf))


def force_length(l: ArrayLike) -> np.ndarray:
    """F_L(l) = exp(−|(l^1.93 − 1)/1.03|^1.87), 1 at the optimal length l = 1."""
    l = np.asarray(l, dtype=float)
    return np.exp(-np.abs((l ** HILL["fl_exp"] - 1.0) / HILL["fl_width"]) ** HILL["fl_power"])


def force_velocity(l: ArrayLike, v: ArrayLike) -> np.ndarray:
    """F_V(l, v): below 1 when shortening (v < 0), above 1 when lengthening; 1 at v = 0."""
    l = np.asarray(l, dtype=float)
    v = np.asarray(v, dtype=float)
    short = (HILL["fv_vmax"] - v) / (HILL["fv_vmax"] + (HILL["fv_c0"] + HILL["fv_c1"] * l) * v)
    slope = HILL["fv_l0"] + HILL["fv_l1"] * l + HILL["fv_l2"] * l * l
    vp = np.maximum(v, 0.0)  # keeps the unused branch finite
    lengthen = (HILL["fv_b0"] - slope * vp) / (HILL["fv_b0"] + vp)
    return np.where(v <= 0.0, short, lengthen)


def passive_parallel(l: ArrayLike) -> np.ndarray:
    """F_P1(l) = 5.42 ln(exp((l − 1.42)/0.052) + 1) (written with logaddexp: no overflow)."""
    z = (np.asarray(l, dtype=float) - HILL["p1_rest"]) / HILL["p1_width"]
    return HILL["p1_gain"] * np.logaddexp(0.0, z)


def passive_compression(l: ArrayLike) -> np.ndarray:
    """F_P2(l) = −0.02 (exp(−18.7 (l − 0.79)) − 1) (the corrected formula), zero at l = 0.79."""
    l = np.asarray(l, dtype=float)
    return HILL["p2_gain"] * (np.exp(HILL["p2_rate"] * (l - HILL["p2_rest"])) - 1.0)


def hill_force(a: ArrayLike, l: ArrayLike, v: ArrayLike) -> np.ndarray:
    """F(a, l, v) = B F_L F_V + F_P1 + B F_P2 (tension, positive contracting)."""
    b = recruitment(a, l)
    return b * force_length(l) * force_velocity(l, v) + passive_parallel(l) + b * (
        passive_compression(l))


@dataclass(frozen=True)
class HillOutput(OutputMap):
    """Output map of a mode whose output ``y`` is the activation: ``F = hill_force(y, l, v)``.

    ``kind`` tells the Taichi kernel which compiled output function to use; ``constants``
    are this module's ``HILL`` table, which the kernel receives in its config.
    """

    kind: str = "hill"
    constants: tuple = tuple(sorted(HILL.items()))

    def __call__(self, y: ArrayLike, length: ArrayLike, velocity: ArrayLike) -> np.ndarray:
        return hill_force(y, length, velocity)


HILL_OUTPUT = HillOutput()


def twitch(t: ArrayLike, c: float, k: int, tau: float) -> np.ndarray:
    """The twitch ``c·t^k·e^{−t/τ}`` for ``t >= 0`` (zero before the spike)."""
    t = np.asarray(t, dtype=float)
    tp = np.maximum(t, 0.0)
    return np.where(t >= 0.0, c * tp**k * np.exp(-tp / tau), 0.0)


def twitch_gain(c: float, k: int, tau: float) -> float:
    """Kick ``g`` of stage 0 that makes stage ``k`` follow ``c·t^k·e^{−t/τ}``: g = c k! τ^k."""
    return c * math.factorial(k) * tau**k


def unit_peak_c(k: int, tau: float) -> float:
    """The ``c`` for which a single twitch peaks at 1 (the peak is at t = kτ)."""
    return 1.0 / ((k * tau) ** k * math.exp(-k)) if k > 0 else 1.0


def cascade_matrix(k: int, tau: float) -> np.ndarray:
    """The k+1-stage cascade ``dx/dt = A x``: −1/τ on the diagonal, 1/τ below it."""
    n = k + 1
    return (np.eye(n, k=-1) - np.eye(n)) / tau


# --------------------------------------------------------------------------- the model

@dataclass(frozen=True)
class HillState:
    """Activation level ``a`` of a rheological state and its activation time constant τ."""

    activation: float
    tau: float = 0.02


@dataclass(frozen=True)
class HillModel(SwitchedModel):
    """The Methods E muscle driven by a switched activation (see the module docstring).

    A stimulus level ``s`` sets the activation ``a_B + s (a_A − a_B)``: a pulse train from 1
    to 0 switches between the tables A and B. ``jump`` applies to "first-order"
    ("identity": a continuous; "projection": a jumps to the target level, which is the
    instantaneous splice); "instant" always projects. "twitch" needs a spike train.
    Initial state: the activation of the mode active at t = 0 (twitch: the cascade at rest).
    """

    A: HillState
    B: HillState
    dynamics: str = "instant"
    jump: str = "projection"
    twitch_stages: int = 3
    twitch_tau: float = 0.0132
    twitch_c: float = 0.0
    arch: str | None = None

    def level(self, s: float) -> float:
        return self.B.activation + s * (self.A.activation - self.B.activation)

    def tau(self, s: float) -> float:
        return self.B.tau + s * (self.A.tau - self.B.tau)

    def mode(self, s: float, name: str) -> LinearMode:
        a = self.level(s)
        if self.dynamics == "instant":
            return LinearMode(name, [[0.0]], [[0.0, 0.0, 0.0]], [1.0], [0, 0, 0],
                              output=HILL_OUTPUT, rest=[a])
        tau = self.tau(s)
        return LinearMode(name, [[-1.0 / tau]], [[a / tau, 0.0, 0.0]], [1.0], [0, 0, 0],
                          output=HILL_OUTPUT)

    def twitch_mode(self) -> LinearMode:
        k = self.twitch_stages
        C = np.zeros(k + 1)
        C[k] = self.A.activation - self.B.activation
        return LinearMode("twitch", cascade_matrix(k, self.twitch_tau), np.zeros((k + 1, 3)),
                          C, [self.B.activation, 0.0, 0.0], output=HILL_OUTPUT)

    @property
    def c(self) -> float:
        return self.twitch_c or unit_peak_c(self.twitch_stages, self.twitch_tau)

    def system(self, length: Length, stimulus: Stimulus) -> SwitchedSystem:
        if self.dynamics == "twitch":
            if not isinstance(stimulus, SpikeTrain):
                raise HybridloopError("twitch activation needs a spike-train stimulus "
                                      "([stimulus] type = \"spikes\")")
            delta = np.zeros(self.twitch_stages + 1)
            delta[0] = twitch_gain(self.c, self.twitch_stages, self.twitch_tau)
            return spike_system(self.twitch_mode(), length, stimulus, delta)
        jump = "projection" if self.dynamics == "instant" else self.jump
        return system_for_stimulus(self.mode, length, stimulus, jump)

    def initial_state(self, system: SwitchedSystem, t0: float = 0.0) -> np.ndarray:
        if self.dynamics == "twitch":
            return np.zeros(self.twitch_stages + 1)
        mode = system.modes[system.mode_before(t0)]
        rest = mode.rest[0] if mode.rest is not None else -mode.B[0, 0] / mode.A[0, 0]
        return np.array([rest])

    def bases(self, length: SineLength, n: int = 512) -> tuple[SampledBasis, SampledBasis]:
        """The fixed-activation loops ``F(a_m, L(φ), v(φ))`` of states A and B (exact)."""
        phi = phase_grid(n)
        t = phi / length.omega
        L, v = length(t), length.velocity(t)
        return tuple(SampledBasis(tuple(phi), tuple(hill_force(st.activation, L, v)),
                                  length.amplitude) for st in (self.A, self.B))

    def level_bases(self, length: SineLength, high: float, low: float
                    ) -> tuple[SampledBasis, SampledBasis]:
        """``F(a, L(φ), v(φ))`` at the activations of the two stimulus levels (exact)."""
        at = replace(self, A=HillState(self.level(high)), B=HillState(self.level(low)))
        return at.bases(length)

    def simulate(self, length: Length, stimulus: Stimulus, *, t_stop: float, dt: float,
                 seed: int = 0, progress: Progress = QUIET) -> Trace:
        """Deterministic (``seed`` unused); extras: the activation and the mode (1 = A)."""
        system = self.system(length, stimulus)
        t, force, states, mode = simulate_system(system, self.initial_state(system), t_stop, dt,
                                                 arch=self.arch)
        L, v = length(t), length.velocity(t)
        activation = np.array([system.modes[name].output_value(x, li, vi)
                               for name, x, li, vi in zip(mode, states, L, v, strict=True)])
        return Trace(t, length(t), stimulus(t), force,
                     {"activation": activation, "mode_A": (mode == "A").astype(float)})


def hill_model(scenario) -> HillModel:
    """Factory of ``[model] type = "hill"``."""
    m = scenario["model"]
    return HillModel(HillState(m["A"]["activation"], m["A"]["tau"]),
                     HillState(m["B"]["activation"], m["B"]["tau"]), dynamics=m["dynamics"],
                     jump=m["jump"], twitch_stages=m["twitch_stages"],
                     twitch_tau=m["twitch_tau"], twitch_c=m["twitch_c"],
                     arch=scenario.taichi_arch)
