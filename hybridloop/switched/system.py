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

import abc
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from ..core.errors import HybridloopError
from ..core.phase import TWO_PI
from ..core.protocol import (
    ConstantStimulus,
    IsometricLength,
    Length,
    PulseTrain,
    SineLength,
    SpikeTrain,
    Stimulus,
    phase_crossings,
)

_FD = 1e-7


def inputs(length: Length, t: float) -> tuple[float, float]:
    """(L(t), v(t)) as floats."""
    return float(length(t)), float(length.velocity(t))


def _fd_jacobian(fun: Callable[[np.ndarray], np.ndarray], x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = _FD * max(1.0, abs(x[i]))
        cols.append((np.asarray(fun(x + e)) - np.asarray(fun(x - e))) / (2 * e[i]))
    return np.array(cols).T.reshape(-1, x.size)


# --------------------------------------------------------------------------- modes


class Mode(abc.ABC):
    """One smooth piece: vector field of the internal state and the force output."""

    name: str
    dim: int

    @abc.abstractmethod
    def rhs(self, t: float, x: np.ndarray, L: float, v: float) -> np.ndarray:
        """dx/dt."""

    @abc.abstractmethod
    def force(self, t: float, x: np.ndarray, L: float, v: float) -> float:
        """The force (positive contracting)."""

    def jacobian(self, t: float, x: np.ndarray, L: float, v: float) -> np.ndarray:
        """∂f/∂x (central differences unless a subclass knows it)."""
        return _fd_jacobian(lambda y: self.rhs(t, y, L, v), x)

    def orbit(self, length: Length, t: float) -> np.ndarray:
        """The state on this mode's own periodic orbit under ``length`` at time ``t``."""
        raise HybridloopError(f"mode {self.name!r} has no known periodic orbit; a projection "
                              "jump onto it is undefined")


@dataclass(frozen=True, eq=False)
class FunctionMode(Mode):
    """A mode from user callables ``rhs(t, x, L, v)``, ``force(t, x, L, v)``."""

    name: str
    dim: int
    rhs_fun: Callable
    force_fun: Callable
    jac_fun: Callable | None = None
    orbit_fun: Callable | None = None  # (length, t) -> state

    def rhs(self, t, x, L, v):
        return np.asarray(self.rhs_fun(t, x, L, v), dtype=float)

    def force(self, t, x, L, v):
        return float(self.force_fun(t, x, L, v))

    def jacobian(self, t, x, L, v):
        if self.jac_fun is None:
            return super().jacobian(t, x, L, v)
        return np.asarray(self.jac_fun(t, x, L, v), dtype=float)

    def orbit(self, length, t):
        if self.orbit_fun is None:
            return super().orbit(length, t)
        return np.asarray(self.orbit_fun(length, t), dtype=float)


class OutputMap(abc.ABC):
    """A nonlinear force of a linear mode's output: ``F = map(y, L, v)``.

    ``kind`` names the force function the Taichi batch compiles for it and ``constants``
    its (name, value) pairs, handed to the kernel in its frozen config (kernels import
    nothing from the package).
    """

    kind: str
    constants: tuple = ()

    @abc.abstractmethod
    def __call__(self, y: ArrayLike, length: ArrayLike, velocity: ArrayLike) -> np.ndarray:
        """The force."""


@dataclass(frozen=True, eq=False)
class LinearMode(Mode):
    """``dx/dt = A x + B u`` and output ``y = C·x + D·u`` with ``u = [1, L, v]``.

    The force is ``y`` itself, or ``output(y, L, v)`` for a nonlinear output map (the Hill
    force of the activation). ``rest`` is the periodic orbit when ``A`` is singular and the
    state is meant to stay constant (instantaneous activation). Taichi batches accept
    exactly these modes.
    """

    name: str
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    output: OutputMap | None = None
    rest: np.ndarray | None = None

    def __post_init__(self) -> None:
        A = np.atleast_2d(np.asarray(self.A, dtype=float))
        n = A.shape[0]
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", np.asarray(self.B, dtype=float).reshape(n, 3))
        object.__setattr__(self, "C", np.asarray(self.C, dtype=float).reshape(n))
        object.__setattr__(self, "D", np.asarray(self.D, dtype=float).reshape(3))
        if self.rest is not None:
            object.__setattr__(self, "rest", np.asarray(self.rest, dtype=float).reshape(n))

    @property
    def dim(self) -> int:  # type: ignore[override]
        return self.A.shape[0]

    @property
    def output_kind(self) -> str:
        return "linear" if self.output is None else self.output.kind

    @property
    def output_constants(self) -> tuple:
        return () if self.output is None else self.output.constants

    def rhs(self, t, x, L, v):
        return self.A @ x + self.B @ np.array([1.0, L, v])

    def jacobian(self, t, x, L, v):
        return self.A

    def output_value(self, x: np.ndarray, L: float, v: float) -> float:
        """y = C·x + D·u (the force of a linear mode, the activation of a Hill mode)."""
        return float(self.C @ x + self.D @ np.array([1.0, L, v]))

    def force(self, t, x, L, v):
        y = self.output_value(x, L, v)
        return y if self.output is None else float(self.output(y, L, v))

    def orbit(self, length: Length, t: float) -> np.ndarray:
        """Closed form of the periodic response to ``L = offset + ΔL sin ωt``.

        ``x = x_dc + Re(X e^{iωt})`` with ``A x_dc = −B u_dc`` and ``(iωI − A) X = B U``,
        ``u_dc = [1, offset, 0]``, ``U = [0, −iΔL, ΔLω]``; singular ``A`` takes the
        least-squares ``x_dc`` (state directions the force does not see).
        """
        if self.rest is not None:
            return self.rest.copy()
        if not isinstance(length, SineLength | IsometricLength):
            raise HybridloopError("a projection jump needs a sinusoidal or isometric length")
        amp = getattr(length, "amplitude", 0.0)
        omega = length.omega or 0.0
        x_dc = np.linalg.lstsq(self.A, -self.B @ np.array([1.0, length.offset, 0.0]),
                               rcond=None)[0]
        if amp == 0.0 or omega == 0.0:
            return x_dc
        U = np.array([0.0, -1j * amp, amp * omega])
        X = np.linalg.solve(1j * omega * np.eye(self.dim) - self.A, self.B @ U)
        return x_dc + np.real(X * np.exp(1j * omega * t))


# --------------------------------------------------------------------------- jumps


class Jump(abc.ABC):
    """A reset ``x⁺ = R(t, x⁻)`` applied at a crossing."""

    @abc.abstractmethod
    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        """x⁺."""

    def jacobian(self, t: float, x: np.ndarray) -> np.ndarray:
        """∂R/∂x (central differences unless known)."""
        return _fd_jacobian(lambda y: self(t, y), x)

    def time_derivative(self, t: float, x: np.ndarray) -> np.ndarray:
        """∂R/∂t, needed by the saltation matrix of a state guard."""
        h = _FD * max(1.0, abs(t))
        return (self(t + h, x) - self(t - h, x)) / (2 * h)

    def affine(self, t: float, n: int) -> tuple[np.ndarray, np.ndarray] | None:
        """(J, c) with ``R(t, x) = J x + c`` when the map is affine in x, else None."""
        return None


class Identity(Jump):
    def __call__(self, t, x):
        return np.array(x, dtype=float)

    def jacobian(self, t, x):
        return np.eye(np.size(x))

    def time_derivative(self, t, x):
        return np.zeros(np.size(x))

    def affine(self, t, n):
        return np.eye(n), np.zeros(n)


IDENTITY = Identity()


@dataclass(frozen=True, eq=False)
class AffineJump(Jump):
    """x⁺ = J x + c."""

    J: np.ndarray
    c: np.ndarray

    def __call__(self, t, x):
        return np.asarray(self.J) @ x + np.asarray(self.c)

    def jacobian(self, t, x):
        return np.asarray(self.J, dtype=float)

    def time_derivative(self, t, x):
        return np.zeros(np.size(x))

    def affine(self, t, n):
        return np.asarray(self.J, dtype=float), np.asarray(self.c, dtype=float)


@dataclass(frozen=True, eq=False)
class Impulse(Jump):
    """x⁺ = x + δ: an impulse such as a stimulus spike kicking an activation cascade."""

    delta: np.ndarray

    def __call__(self, t, x):
        return np.asarray(x, dtype=float) + np.asarray(self.delta, dtype=float)

    def jacobian(self, t, x):
        return np.eye(np.size(x))

    def time_derivative(self, t, x):
        return np.zeros(np.size(x))

    def affine(self, t, n):
        return np.eye(n), np.asarray(self.delta, dtype=float).reshape(n)


@dataclass(frozen=True, eq=False)
class Projection(Jump):
    """x⁺ = the target mode's periodic-orbit state at the same time: the instantaneous splice.

    The Jacobian is zero: every pre-jump state lands on the same point, so a cycle with a
    projection has a zero multiplier in that direction.
    """

    target: Mode
    length: Length

    def __call__(self, t, x):
        return self.target.orbit(self.length, t)

    def jacobian(self, t, x):
        return np.zeros((np.size(x), np.size(x)))

    def affine(self, t, n):
        return np.zeros((n, n)), self.target.orbit(self.length, t)


@dataclass(frozen=True, eq=False)
class UserJump(Jump):
    """A user map ``fun(t, x)`` with an optional Jacobian ``jac(t, x)``."""

    fun: Callable
    jac: Callable | None = None

    def __call__(self, t, x):
        return np.asarray(self.fun(t, x), dtype=float)

    def jacobian(self, t, x):
        return super().jacobian(t, x) if self.jac is None else np.asarray(self.jac(t, x))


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
        return _fd_jacobian(lambda z: np.array([self(t, z)]), y)[0]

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
