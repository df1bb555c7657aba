"""Piecewise-smooth switched systems: modes, switching planes, state guards and jump maps.

A switched material has an internal state ``x`` (dimension ``n``) driven by the imposed
length: in mode ``m``, ``dx/dt = f_m(t, x, L(t), v(t))`` and the force is
``F = h_m(t, x, L, v)``. Modes change at
- **switching planes** (``Switch``): phase planes ``ωt ≡ φ (mod 2π)`` whose crossing times
  are known, so integrators step to them exactly;
- **state guards** (``StateGuard``): ``g(t, x) = 0`` crossings located by root finding, with a
  direction; without a reset they are non-terminal section crossings that are only recorded.
At a crossing a **jump map** ``x⁺ = R(t, x⁻)`` acts: identity, affine, impulse (a stimulus
spike), projection onto the target mode's periodic orbit (the paper's instantaneous splice)
or a user map; each has a Jacobian (exact where known, finite differences otherwise).

Guards follow scipy's event convention: ``guard(t, y) -> float`` with attributes
``terminal`` and ``direction``, so they can be passed to ``solve_ivp(events=...)``.
A mode's inputs are ``u = [1, L, v]``; time is the model's own unit.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import HybridloopError
from ..core.phase import TWO_PI
from ..core.protocol import (
    ConstantStimulus,
    Length,
    PulseTrain,
    SpikeTrain,
    Stimulus,
    phase_crossings,
)
from .jumps import IDENTITY, Impulse, Jump, Projection
from .modes import _FD, Mode, fd_jacobian, inputs

# --------------------------------------------------------------------------- guards


@dataclass(frozen=True, eq=False)
class Switch:
    """A switching plane ``ωt ≡ phase (mod 2π)`` (radians): crossing times are known.

    ``target`` is the mode after the crossing (None keeps the mode: an impulse or a pure
    section). As a scipy event, ``switch(t, y)`` is the phase difference wrapped to
    [−π, π), rising through zero at the plane (``direction = +1``).
    """

    phase: float
    omega: float
    target: str | None = None
    jump: Jump = IDENTITY
    name: str = "switch"
    terminal: bool = False
    direction: float = 1.0

    def times(self, t_start: float, t_stop: float) -> np.ndarray:
        """Crossing times in [t_start, t_stop)."""
        return phase_crossings(self.phase, self.omega, t_start, t_stop)

    def __call__(self, t: float, y: np.ndarray) -> float:
        return float(np.mod(self.omega * t - self.phase + np.pi, TWO_PI) - np.pi)


@dataclass(frozen=True, eq=False)
class StateGuard:
    """A threshold ``fun(t, y) = 0`` located by root finding, crossing with ``direction``.

    ``direction`` +1 counts rising crossings only, −1 falling, 0 both. With ``jump`` or
    ``target`` set it resets (and, if ``terminal``, stops the integration); otherwise it is
    a non-terminal section crossing that is only recorded. ``modes`` restricts it to some
    modes; ``gradient(t, y)`` speeds up the saltation matrix (differences otherwise).
    """

    fun: Callable
    direction: float = 0.0
    terminal: bool = False
    target: str | None = None
    jump: Jump | None = None
    name: str = "guard"
    modes: tuple[str, ...] | None = None
    gradient: Callable | None = None

    def __call__(self, t: float, y: np.ndarray) -> float:
        return float(self.fun(t, y))

    @property
    def resets(self) -> bool:
        return self.jump is not None or self.target is not None

    def active(self, mode: str) -> bool:
        return self.modes is None or mode in self.modes

    def grad(self, t: float, y: np.ndarray) -> np.ndarray:
        if self.gradient is not None:
            return np.asarray(self.gradient(t, y), dtype=float)
        return fd_jacobian(lambda z: np.array([self(t, z)]), y)[0]

    def dtime(self, t: float, y: np.ndarray) -> float:
        h = _FD * max(1.0, abs(t))
        return (self(t + h, y) - self(t - h, y)) / (2 * h)


# --------------------------------------------------------------------------- systems


@dataclass(frozen=True, eq=False)
class SwitchedSystem:
    """Modes by name, the imposed length, switching planes and state guards."""

    modes: Mapping[str, Mode]
    length: Length
    switches: tuple[Switch, ...] = ()
    guards: tuple[StateGuard, ...] = ()
    default_mode: str | None = None
    omega: float | None = None
    labels: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        dims = {m.dim for m in self.modes.values()}
        if len(dims) != 1:
            raise HybridloopError(f"modes differ in state dimension: {sorted(dims)}")
        if self.omega is None:
            object.__setattr__(self, "omega", self.length.omega)
        if self.default_mode is None:
            object.__setattr__(self, "default_mode", next(iter(self.modes)))

    @property
    def dim(self) -> int:
        return next(iter(self.modes.values())).dim

    @property
    def period(self) -> float:
        if not self.omega:
            raise HybridloopError("the system has no cycle (omega is unset)")
        return TWO_PI / self.omega

    def mode_before(self, t: float) -> str:
        """The mode active just before ``t``: the target of the latest earlier switch."""
        if not self.switches or not self.omega:
            return self.default_mode
        latest, mode = -np.inf, self.default_mode
        for sw in self.switches:
            if sw.target is None:
                continue
            times = sw.times(t - self.period, t)
            times = times[times < t - 1e-12 * max(1.0, abs(t))]
            if times.size and times[-1] > latest:
                latest, mode = times[-1], sw.target
        return mode

    def schedule(self, t_start: float, t_stop: float) -> list[tuple[float, list[Switch]]]:
        """Known crossings in [t_start, t_stop), grouped by time, in time order."""
        items = sorted(((float(t), k) for k, sw in enumerate(self.switches)
                        for t in sw.times(t_start, t_stop)))
        groups: list[tuple[float, list[Switch]]] = []
        tol = 1e-11 * max(1.0, abs(t_stop))
        for t, k in items:
            if groups and abs(t - groups[-1][0]) <= tol:
                groups[-1][1].append(self.switches[k])
            else:
                groups.append((t, [self.switches[k]]))
        return groups

    def rhs(self, mode: str, t: float, x: np.ndarray) -> np.ndarray:
        L, v = inputs(self.length, t)
        return self.modes[mode].rhs(t, x, L, v)

    def force(self, mode: str, t: float, x: np.ndarray) -> float:
        L, v = inputs(self.length, t)
        return self.modes[mode].force(t, x, L, v)


def pulse_train_system(mode_a: Mode, mode_b: Mode, length: Length, stimulus: PulseTrain,
                       jump: str = "identity") -> SwitchedSystem:
    """Mode "A" for φ_A <= ωt < φ_B (mod 2π) and "B" otherwise; jumps "identity" or "projection".

    The switch phases come from the stimulus (radians); a projection lands on the target
    mode's periodic orbit, which is the instantaneous splice of the two basis orbits.
    """
    def into(mode: Mode) -> Jump:
        return Projection(mode, length) if jump == "projection" else IDENTITY

    omega = stimulus.omega
    switches = (Switch(stimulus.phi_on, omega, "A", into(mode_a), "P_A"),
                Switch(stimulus.phi_off, omega, "B", into(mode_b), "P_B"))
    return SwitchedSystem({"A": mode_a, "B": mode_b}, length, switches, default_mode="B",
                          omega=omega)


def spike_system(mode: Mode, length: Length, spikes: SpikeTrain,
                 delta: np.ndarray) -> SwitchedSystem:
    """One mode kicked by ``x += delta`` at every spike (phases repeat each length cycle)."""
    omega = spikes.omega
    switches = tuple(Switch(spikes.first_phase + k * spikes.interval * omega, omega, None,
                            Impulse(np.asarray(delta, dtype=float)), f"spike{k}")
                     for k in range(spikes.count))
    return SwitchedSystem({mode.name: mode}, length, switches, omega=omega)


def constant_system(mode: Mode, length: Length) -> SwitchedSystem:
    """A single smooth mode (a basis loop's system)."""
    return SwitchedSystem({mode.name: mode}, length)


def system_for_stimulus(make_mode: Callable[[float, str], Mode], length: Length,
                        stimulus: Stimulus, jump: str = "identity") -> SwitchedSystem:
    """The system of a material whose mode at stimulus level ``s`` is ``make_mode(s, name)``.

    A pulse train gives modes "A" (level ``high``) and "B" (level ``low``) switched at its
    phases; a constant stimulus gives one mode, named "A" at level 1, "B" at level 0.
    """
    if isinstance(stimulus, PulseTrain):
        return pulse_train_system(make_mode(stimulus.high, "A"), make_mode(stimulus.low, "B"),
                                  length, stimulus, jump)
    if isinstance(stimulus, ConstantStimulus):
        s = stimulus.value
        name = "A" if s == 1.0 else ("B" if s == 0.0 else f"s={s:g}")
        return SwitchedSystem({name: make_mode(s, name)}, length, omega=length.omega)
    raise HybridloopError(f"a {type(stimulus).__name__} cannot drive this switched model "
                          "(use a pulse-train or constant stimulus)")
