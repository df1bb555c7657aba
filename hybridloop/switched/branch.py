"""The pieces of a continuation branch: settings, branch points, special points, the
pseudo-arclength corrector and the test functions.

``continuation`` drives them, and ``continuation_events`` watches and locates sign changes
between points."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.errors import HybridloopError
from .sensitivity import Family, MapValue, cycle_map

GRAZE = 1e-6  # normalised guard-crossing speed below which a crossing counts as grazing


@dataclass(frozen=True)
class Settings:
    """Step controls in the parameter's units; ``dt`` the RK4 step; ``cycles`` 2 for P∘P."""

    start: float
    stop: float
    step: float
    min_step: float
    max_step: float
    max_points: int = 200
    dt: float = 0.01
    cycles: int = 1
    newton_tol: float = 1e-11
    max_newton: int = 8
    transient: int = 3


@dataclass
class BranchPoint:
    p: float
    x: np.ndarray
    work: float  # net work per length cycle
    mean_power: float  # work × cycles per unit time
    multipliers: np.ndarray  # complex, largest modulus first
    tangent: np.ndarray  # unit tangent in scaled coordinates, last entry dp
    tests: np.ndarray  # det(M − I), det(M + I), pair product
    special: str = ""
    sigma: float = 0.0  # predictor step from the previous point (located points)

    @property
    def max_abs_multiplier(self) -> float:
        return float(np.max(np.abs(self.multipliers))) if self.multipliers.size else 0.0

    @property
    def stable(self) -> bool:
        return self.max_abs_multiplier < 1.0


@dataclass
class SpecialPoint:
    kind: str  # "fold", "branch-point", "period-doubling", "neimark-sacker"
    point: BranchPoint
    after: int  # index of the branch point it follows


@dataclass
class Branch:
    parameter: str
    points: list[BranchPoint]
    special: list[SpecialPoint] = field(default_factory=list)
    stop_reason: str = ""
    cycles: int = 1
    signature: tuple[str, ...] = ()


class _Solver:
    """The scaled problem of one family: evaluation, corrector, tangent."""

    def __init__(self, family: Family, st: Settings, x_scale: float):
        self.family, self.st = family, st
        self.sx = x_scale
        self.sp = abs(st.stop - st.start) or 1.0
        self.iterations = 0

    def value(self, u: np.ndarray, work: bool = False) -> MapValue:
        return cycle_map(self.family, u[:-1] * self.sx, u[-1] * self.sp, dt=self.st.dt,
                         cycles=self.st.cycles, work=work)

    def jacobian(self, mv: MapValue) -> np.ndarray:
        n = mv.x.size
        return np.hstack([mv.monodromy - np.eye(n), (mv.dp * self.sp / self.sx)[:, None]])

    def residual(self, mv: MapValue) -> np.ndarray:
        return (mv.px - mv.x) / self.sx

    def converged(self, mv: MapValue) -> bool:
        return (np.linalg.norm(mv.px - mv.x)
                <= self.st.newton_tol * max(1.0, float(np.linalg.norm(mv.x))))

    def correct(self, u_pred: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, MapValue] | None:
        """Newton on [P − x; t·(u − u_pred)] = 0; None if it fails to converge."""
        u, last, update = u_pred.copy(), np.inf, np.inf
        for iteration in range(self.st.max_newton):
            self.iterations = iteration
            # the work integrand (the costly force) only once the next point is likely final
            work = update < 1e-5
            try:
                mv = self.value(u, work=work)
            except HybridloopError:
                return None
            r = self.residual(mv)
            if self.converged(mv):
                return u, (mv if work else self.value(u, work=True))
            norm = float(np.linalg.norm(r))
            if norm > 2 * last:
                return None
            last = norm
            A = np.vstack([self.jacobian(mv), t])
            b = -np.append(r, t @ (u - u_pred))
            try:
                du = np.linalg.solve(A, b)
            except np.linalg.LinAlgError:
                return None
            u, update = u + du, float(np.linalg.norm(du))
        return None

    def natural(self, x: np.ndarray, p: float) -> tuple[np.ndarray, MapValue] | None:
        """Newton in x at fixed p."""
        for _ in range(self.st.max_newton + 4):
            mv = cycle_map(self.family, x, p, dt=self.st.dt, cycles=self.st.cycles, work=True)
            if self.converged(mv):
                return np.append(x / self.sx, p / self.sp), mv
            x = x - np.linalg.lstsq(mv.monodromy - np.eye(x.size), mv.px - x, rcond=None)[0]
        return None

    def tangent(self, mv: MapValue, previous: np.ndarray | None, sign: float) -> np.ndarray:
        """Unit null vector of J, oriented along ``previous`` (or with dp of ``sign``)."""
        J = self.jacobian(mv)
        t = np.linalg.svd(J)[2][-1]
        ref = t @ previous if previous is not None else t[-1] * sign
        return t if ref >= 0 else -t


def test_functions(M: np.ndarray) -> np.ndarray:
    """det(M − I), det(M + I) and ∏_{i<j}(μ_i μ_j − 1) (1 for a one-dimensional state)."""
    n = M.shape[0]
    mu = np.linalg.eigvals(M)
    pairs = [mu[i] * mu[j] - 1.0 for i in range(n) for j in range(i + 1, n)]
    return np.array([np.linalg.det(M - np.eye(n)), np.linalg.det(M + np.eye(n)),
                     float(np.real(np.prod(pairs))) if pairs else 1.0])


def _sorted(mu: np.ndarray) -> np.ndarray:
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def make_point(solver: _Solver, u: np.ndarray, mv: MapValue, t: np.ndarray) -> BranchPoint:
    omega = mv.system.omega
    mu = _sorted(np.linalg.eigvals(mv.monodromy))
    return BranchPoint(float(u[-1] * solver.sp), mv.x.copy(), mv.work,
                       mv.work * omega / (2 * np.pi), mu, t, test_functions(mv.monodromy))


def first_point(family: Family, x0, st: Settings) -> tuple[np.ndarray, MapValue]:
    """The periodic orbit at ``start``: ``transient`` cycles, then Newton in x."""
    x = np.asarray(x0, dtype=float)
    for _ in range(st.transient):
        x = cycle_map(family, x, st.start, dt=st.dt, cycles=st.cycles, work=False).px
    scale = max(1.0, float(np.max(np.abs(x))))
    found = _Solver(family, st, scale).natural(x, st.start)
    if found is None:
        raise HybridloopError(f"no periodic orbit found at {family.name} = {st.start:g} "
                              "(Newton's method did not converge)")
    return found[1].x, found[1]
