"""Jump (reset) maps ``x⁺ = R(t, x⁻)`` applied where a switching plane or guard is crossed.

Identity, affine, impulse (a stimulus spike), projection onto the target mode's periodic
orbit (the paper's instantaneous splice) and user maps. Each gives its Jacobian ∂R/∂x and
time derivative ∂R/∂t (for saltation matrices); ``affine`` tells the Taichi batch when a map
is ``J x + c``.
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..core.protocol import Length
from .modes import _FD, Mode, fd_jacobian


class Jump(abc.ABC):
    """A reset ``x⁺ = R(t, x⁻)`` applied at a crossing."""

    @abc.abstractmethod
    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        """x⁺."""

    def jacobian(self, t: float, x: np.ndarray) -> np.ndarray:
        """∂R/∂x (central differences unless known)."""
        return fd_jacobian(lambda y: self(t, y), x)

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
