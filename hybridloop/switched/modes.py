"""Modes of a switched system: smooth pieces ``dx/dt = f_m(t, x, L, v)``, ``F = h_m(...)``.

``LinearMode`` (``dx/dt = A x + B u``, ``u = [1, L, v]``, force ``y = C·x + D·u`` or a
nonlinear ``OutputMap`` of it) is what the Taichi batch integrates; ``FunctionMode`` takes
any callables. Jacobians are exact where known, central differences otherwise.
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..core.errors import HybridloopError
from ..core.protocol import IsometricLength, Length, SineLength

_FD = 1e-7


def inputs(length: Length, t: float) -> tuple[float, float]:
    """(L(t), v(t)) as floats."""
    return float(length(t)), float(length.velocity(t))


def fd_jacobian(fun: Callable[[np.ndarray], np.ndarray], x: np.ndarray) -> np.ndarray:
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
        return fd_jacobian(lambda y: self.rhs(t, y, L, v), x)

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
