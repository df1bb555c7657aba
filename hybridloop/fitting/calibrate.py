"""Least-squares calibration of model parameters: bounded, log-scaled, multi-start, with errors.

``calibrate`` minimises ½‖r(θ)‖² over box bounds with ``scipy.optimize.least_squares``. A
parameter whose bounds are positive is searched in ln θ (so a step is relative and the
bounds stay positive); the others in θ. The residual function takes a *batch* of parameter
vectors, one row each, and returns one residual row per vector: the forward-difference
Jacobian asks for all p perturbed vectors at once, so a model with a batch integrator runs
them together (and an executor runs them in parallel).

At the optimum the errors come from the Jacobian J in the parameters' own units:
Cov = s² (JᵀJ)⁻¹ with s² = ‖r‖²/(n − p). The singular values of the scaled Jacobian say
whether that inverse means anything: a direction whose singular value is below
``rcond``·σ_max changes the residual by nothing the data resolve, and is reported by the
parameters it mixes (``Direction``) instead of intervals (every parameter with a weight in
it then has ``stderr`` None). Multi-start: the first start is the given one, the others a
Latin hypercube over the (scaled) box; the best optimum wins.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..core.random import unit_design

Z95 = 1.959963984540054  # two-sided 95 % quantile of the normal distribution
RCOND = 1e-5  # a singular value below RCOND·σ_max is "near zero": its direction is undetermined
FD_STEP = 1e-6  # forward-difference step, relative in the scaled variable
AT_BOUND = 1e-6  # a value within AT_BOUND of a bound (scaled, relative to the range) is at it


@dataclass(frozen=True)
class Parameter:
    """One fitted key: its start and its bounds (``lo < start < hi``, or on a bound)."""

    key: str
    start: float
    lo: float
    hi: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lo) and math.isfinite(self.hi) and self.lo < self.hi):
            raise ValueError(f"parameter {self.key!r}: expected finite bounds lo < hi, got "
                             f"[{self.lo!r}, {self.hi!r}]")
        if not self.lo <= self.start <= self.hi:
            raise ValueError(f"parameter {self.key!r}: start {self.start!r} outside the bounds "
                             f"[{self.lo!r}, {self.hi!r}]")

    @property
    def log(self) -> bool:
        """Searched in ln θ: positive bounds."""
        return self.lo > 0

    def scaled(self, value: float) -> float:
        return math.log(value) if self.log else float(value)

    def natural(self, u: float) -> float:
        return math.exp(u) if self.log else float(u)

    def dnatural(self, u: float) -> float:
        """dθ/du at u."""
        return math.exp(u) if self.log else 1.0


@dataclass(frozen=True)
class Estimate:
    """One parameter at the optimum; ``stderr``/``ci95`` None where undetermined."""

    key: str
    value: float
    stderr: float | None
    ci95: tuple[float, float] | None
    at_bound: bool
    determined: bool


@dataclass(frozen=True)
class Direction:
    """A near-null direction of the scaled Jacobian: its singular value relative to the
    largest, and each parameter's component (unit vector in the scaled variables)."""

    relative_singular_value: float
    components: dict[str, float]


@dataclass(frozen=True)
class Evaluation:
    """One parameter vector that the model ran: for ``fit_history.csv``."""

    index: int
    start: int
    values: tuple[float, ...]
    cost: float
    jacobian: bool  # run for a finite difference, not as an iterate


@dataclass
class FitResult:
    """What ``calibrate`` found (``parameters`` in the order given)."""

    parameters: list[Estimate]
    cost: float  # ½‖r‖² at the optimum
    evaluations: int  # parameter vectors run, over every start
    converged: bool
    correlation: np.ndarray | None  # None when some direction is undetermined
    singular_values: np.ndarray  # of the scaled Jacobian at the optimum
    undetermined: list[Direction]
    residuals: np.ndarray
    jacobian: np.ndarray  # ∂r/∂θ in the parameters' own units
    s2: float | None  # residual variance ‖r‖²/(n − p); None when n <= p
    message: str
    start_costs: list[float]
    history: list[Evaluation] = field(default_factory=list)

    @property
    def values(self) -> dict[str, float]:
        return {e.key: e.value for e in self.parameters}


BatchResiduals = Callable[[np.ndarray], np.ndarray]


class _Counter:
    """The residual function seen by scipy, with every evaluation recorded."""

    def __init__(self, residuals: BatchResiduals, params: Sequence[Parameter],
                 step: float = FD_STEP):
        self.residuals, self.params, self.step = residuals, list(params), step
        self.history: list[Evaluation] = []
        self.start = 0
        self._last: tuple[np.ndarray, np.ndarray] | None = None

    def natural(self, U: np.ndarray) -> np.ndarray:
        return np.array([[p.natural(u) for p, u in zip(self.params, row, strict=True)]
                         for row in np.atleast_2d(U)])

    def run(self, U: np.ndarray, jacobian: bool) -> np.ndarray:
        X = self.natural(U)
        R = np.asarray(self.residuals(X), dtype=float)
        if R.ndim != 2 or R.shape[0] != X.shape[0]:
            raise ValueError(f"residuals: expected one row per parameter vector, got shape "
                             f"{R.shape} for {X.shape[0]} vectors")
        for x, r in zip(X, R, strict=True):
            self.history.append(Evaluation(len(self.history), self.start, tuple(map(float, x)),
                                           0.5 * float(r @ r), jacobian))
        return R

    def fun(self, u: np.ndarray) -> np.ndarray:
        if self._last is not None and np.array_equal(self._last[0], u):
            return self._last[1]
        r = self.run(u[None, :], jacobian=False)[0]
        self._last = (u.copy(), r)
        return r

    def jac(self, u: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        r0 = self.fun(u)
        steps = self.step * np.maximum(1.0, np.abs(u))
        steps = np.where(u + steps > hi, -steps, steps)  # step inside the box
        U = u[None, :] + np.diag(steps)
        R = self.run(U, jacobian=True)
        return ((R - r0[None, :]) / steps[:, None]).T


def latin_hypercube(n: int, lo: np.ndarray, hi: np.ndarray, seed: int) -> np.ndarray:
    """n points in the box, one in each of n bins of every axis (scipy.stats.qmc)."""
    if n <= 0:
        return np.zeros((0, lo.size))
    return lo + (hi - lo) * unit_design("lhs", n, lo.size, seed)


def calibrate(residuals: BatchResiduals, parameters: Sequence[Parameter], *,
              starts: int = 1, seed: int = 0, max_evaluations: int | None = None,
              rcond: float = RCOND, step: float = FD_STEP,
              on_start: Callable[[int], None] | None = None) -> FitResult:
    """Fit ``parameters`` to ``residuals`` (a batch function: (m, p) values → (m, n) rows).

    ``starts``: the given start, then ``starts − 1`` Latin-hypercube starts (seeded by
    ``seed``). ``max_evaluations`` bounds scipy's function evaluations per start. ``step``
    is the forward-difference step relative to max(1, |u|) in the scaled variable: larger
    for a Monte Carlo with common random numbers, whose differences are discrete.
    """
    from scipy.optimize import least_squares

    params = list(parameters)
    if not params:
        raise ValueError("parameters: expected at least one parameter")
    if starts < 1:
        raise ValueError(f"starts: expected an integer >= 1, got {starts!r}")
    lo = np.array([p.scaled(p.lo) for p in params])
    hi = np.array([p.scaled(p.hi) for p in params])
    first = np.array([p.scaled(p.start) for p in params])
    points = np.vstack([first[None, :], latin_hypercube(starts - 1, lo, hi, seed)])
    if not (math.isfinite(step) and 0 < step < 1):
        raise ValueError(f"step: expected a number in (0, 1), got {step!r}")
    counter = _Counter(residuals, params, step)
    best, best_start, costs = None, 0, []
    for k, u0 in enumerate(points):
        counter.start = k
        if on_start is not None:
            on_start(k)
        sol = least_squares(counter.fun, np.clip(u0, lo, hi),
                            jac=lambda u: counter.jac(u, lo, hi), bounds=(lo, hi),
                            method="trf", x_scale="jac", max_nfev=max_evaluations)
        costs.append(float(sol.cost))
        if best is None or sol.cost < best.cost:
            best, best_start = sol, k
    assert best is not None
    counter.start = best_start  # the summary's runs belong to the start they describe
    return _summarise(counter, params, best, lo, hi, costs, rcond)


def _summarise(counter: _Counter, params: list[Parameter], sol, lo: np.ndarray,
               hi: np.ndarray, costs: list[float], rcond: float) -> FitResult:
    u = np.asarray(sol.x, dtype=float)
    r = counter.fun(u)
    Ju = counter.jac(u, lo, hi)  # a fresh Jacobian at the optimum, not scipy's last one
    scale = np.array([p.dnatural(ui) for p, ui in zip(params, u, strict=True)])
    J = Ju / scale[None, :]  # ∂r/∂θ = ∂r/∂u · du/dθ
    n, p = r.size, len(params)
    s2 = float(r @ r) / (n - p) if n > p else None
    _, sv, vt = np.linalg.svd(Ju, full_matrices=False)
    top = float(sv[0]) if sv.size and sv[0] > 0 else 0.0
    null = [i for i, s in enumerate(sv) if top == 0.0 or s <= rcond * top]
    undetermined = [Direction(float(sv[i] / top) if top else 0.0,
                              {q.key: float(vt[i, j]) for j, q in enumerate(params)})
                    for i in null]
    loose = set()
    for d in undetermined:
        loose |= {k for k, c in d.components.items() if abs(c) > 1e-3}
    inverse = np.linalg.inv(J.T @ J) if not null else None
    cov = s2 * inverse if inverse is not None and s2 is not None else None
    estimates = []
    for j, q in enumerate(params):
        value = q.natural(u[j])
        span = hi[j] - lo[j]
        at_bound = bool(min(u[j] - lo[j], hi[j] - u[j]) <= AT_BOUND * span)
        determined = q.key not in loose
        stderr = ci = None
        if cov is not None and determined:
            stderr = float(math.sqrt(max(cov[j, j], 0.0)))
            ci = (value - Z95 * stderr, value + Z95 * stderr)
        estimates.append(Estimate(q.key, float(value), stderr, ci, at_bound, determined))
    correlation = None
    if inverse is not None:
        d = np.sqrt(np.clip(np.diag(inverse), 0.0, None))
        with np.errstate(invalid="ignore", divide="ignore"):
            correlation = inverse / np.outer(d, d)
    return FitResult(estimates, 0.5 * float(r @ r), len(counter.history), bool(sol.success),
                     correlation, sv, undetermined, r, J, s2, str(sol.message), costs,
                     counter.history)
