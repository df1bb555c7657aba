"""Isometric steady states of the mean-field lattice: relaxation, then constrained Newton.

The right-hand side has linear invariants (sites = 1; strain mass = attached fraction;
clusters = gaps in the runs closure: ``Lattice.invariant_rows``), so its Jacobian is
singular along them; Newton's step solves the stacked system ``[J; W] δ = [−f; c − W x]``
in the least-squares sense, which keeps the invariants and selects the steady state of
this invariant set.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ...core.errors import HybridloopError
from .rhs import Lattice


def jacobian(lat: Lattice, x: np.ndarray, L: float, eps: float) -> np.ndarray:
    """∂f/∂x by complex steps (exact to round-off), all columns in one batched call."""
    h = 1e-30
    cols = x[:, None] + 1j * h * np.eye(x.size)
    return lat.rhs(cols, L, eps).imag / h


def steady_state(lat: Lattice, x0: np.ndarray, eps: float, L: float, *,
                 relax: Callable | None = None, duration: float = 30.0, tol: float = 1e-8,
                 max_newton: int = 30) -> np.ndarray:
    """f(x) = 0 on the invariant set of x0, from x0 relaxed for ``duration`` by ``relax``."""
    x = relax(lat, x0, eps, L, duration) if relax is not None else np.array(x0, dtype=float)
    W = lat.invariant_rows
    target = W @ x  # keep the invariants of the start (sites = 1, mass = attached, ...)
    best = np.inf
    for _ in range(max_newton):
        f = lat.rhs(x, L, eps)
        size = float(np.max(np.abs(f)))
        if size <= tol or (size < 1e3 * tol and size > 0.5 * best):  # converged, or at
            break  # the round-off floor of the Jacobian
        best = min(best, size)
        J = jacobian(lat, x, L, eps)
        A = np.vstack([J, W])
        b = np.concatenate([-f, target - W @ x])
        dx = np.linalg.lstsq(A, b, rcond=None)[0]
        step, floor = 1.0, -1e-9 * float(np.max(np.abs(x)))
        while np.any(x + step * dx < floor) and step > 1e-3:  # stay (nearly) non-negative
            step *= 0.5
        x = x + step * dx
    else:
        raise HybridloopError(f"mean-field steady state at ε = {eps:g}: Newton did not "
                              f"converge (|f| = {np.max(np.abs(f)):.3g})")
    lat.check(x[:, None])
    return x
