"""Leave-one-out fits of the stimulated basis loop (Methods C, paper Fig 5).

Every loop i of a set differs only in its stimulus (timing or pattern). With an activation
``a_i(φ)`` built from the twitch (``fitting.twitch``) the force is modelled as

    F_i(φ) = a_i(φ)·F_A(φ) + (1 − a_i(φ))·F_B(φ),
    F_X(φ) = F_X0 + ΔL_i Σ_k (E′_X,k sin kφ + E″_X,k cos kφ),

with ``F_B = 0`` unless ``passive`` (the paper's sculpin fit: three parameters F_A0, E′_A,
E″_A). The basis parameters enter linearly and are solved by least squares; the optional
onset ``delay`` (s, shifts every spike) and the saturation λ of a non-linear summation
are found around them by ``scipy.optimize.least_squares`` (variable projection). Fold i
fits all loops but i and predicts loop i; its score is the standard Pearson r
(``core.work.pearson_r``) and the net work of measured and predicted loops. Two naive
predictions give the scores a scale: the mean of the other loops at the same phase, and
that mean after shifting each other loop by its difference in stimulus phase. Error
bars (``bootstrap``): every fold recomputed on whole-cycle bootstrap draws of the loops'
kept cycles (``data.bootstrap``, the recorded flow chart's resampling).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..core.work import net_work, pearson_r
from ..data.bootstrap import Spread, band, draws, spread
from .activation_sources import spectral
from .twitch import Twitch, activations, saturate

SUMMATIONS = ("linear", "saturating")
# λ of the saturating summation and the lag τ are fitted as logarithms within wide bounds
# (λ: 1e-3 is linear to 0.05 %, 1e3 is a step; τ: 1e-4 T is none, 10 T filters everything),
# so a bound is reached only when the data ask for that limit; it is then reported.
SATURATION_BOUNDS = (1e-3, 1e3)
LAG_BOUNDS = (1e-4, 10.0)  # × the period


@dataclass(frozen=True)
class LoopData:
    """One measured cycle on the phase grid ``2πk/n``; ``spikes`` are the stimulus times (s)
    within the cycle measured from phase 0, ``stimulus_phase`` (rad) that of the first."""

    name: str
    phase: np.ndarray
    length: np.ndarray
    force: np.ndarray
    amplitude: float
    spikes: np.ndarray
    stimulus_phase: float
    cycles: np.ndarray | None = None  # force of each kept cycle (cycles × phases), if known

    def kept_cycles(self) -> np.ndarray:
        """The force of each kept cycle (cycles × phases); one row, the loop, if not known."""
        return np.atleast_2d(self.force if self.cycles is None else self.cycles)


@dataclass(frozen=True)
class LoopSet:
    """Loops of one muscle at one frequency; ``work_factor`` turns force×length into J."""

    loops: tuple[LoopData, ...]
    period: float
    twitch: Twitch
    method: str = "offset"
    work_factor: float = 1.0
    force_unit: str = "mN"
    length_unit: str = "mm"
    measured: tuple[np.ndarray, ...] | None = None  # a measured source's s_i(φ), else None


@dataclass(frozen=True)
class FitOptions:
    """What is fitted besides the stimulated basis loop (see the module docstring)."""

    passive: bool = False
    harmonics: int = 1
    fit_delay: bool = False
    delay: float = 0.0
    summation: str = "linear"
    saturation: float = 1.0
    fit_lag: bool = False
    lag: float = 0.0  # s: the first-order lag τ (the starting value when fitted)

    def __post_init__(self) -> None:
        if self.summation not in SUMMATIONS:
            raise ValueError(f"summation must be one of {SUMMATIONS}, got {self.summation!r}")
        if self.harmonics < 1:
            raise ValueError("harmonics must be >= 1")


@dataclass
class Fit:
    """Fitted parameters (names as in ``parameter_names``), their standard errors (linear
    parameters, from the residual variance), and the activations used."""

    params: dict[str, float]
    stderr: dict[str, float]
    activation: list[np.ndarray]
    rss: float
    at_bound: dict[str, str] = field(default_factory=dict)  # fitted name → "lower"/"upper"


@dataclass
class Fold:
    held_out: int
    fit: Fit
    predicted: np.ndarray
    r: float
    work_measured: float
    work_predicted: float
    baseline: dict[str, dict[str, float]] = field(default_factory=dict)


def parameter_names(options: FitOptions) -> list[str]:
    names = []
    for state in ("A", "B") if options.passive else ("A",):
        names.append(f"F_{state}0")
        for k in range(1, options.harmonics + 1):
            names += [f"E_storage_{state}{k}", f"E_loss_{state}{k}"]
    return names


def _columns(loop: LoopData, a: np.ndarray, options: FitOptions) -> np.ndarray:
    k = np.arange(1, options.harmonics + 1)
    kp = np.multiply.outer(loop.phase, k)
    shape = np.column_stack([np.ones_like(loop.phase)] + [
        col for j in range(k.size) for col in (loop.amplitude * np.sin(kp[:, j]),
                                                loop.amplitude * np.cos(kp[:, j]))])
    blocks = [a[:, None] * shape]
    if options.passive:
        blocks.append((1.0 - a)[:, None] * shape)
    return np.hstack(blocks)


def _activations(data: LoopSet, options: FitOptions, delay: float, lam: float,
                 lag: float = 0.0) -> list[np.ndarray]:
    """source → saturating summation → delay (measured sources) → first-order lag."""
    omega = 2 * np.pi / data.period
    lam = lam if options.summation == "saturating" else 0.0
    if data.measured is not None:
        return [spectral(saturate(s, lam), omega, lag, delay) for s in data.measured]
    t = data.loops[0].phase / omega
    acts = activations(data.twitch, [lp.spikes + delay for lp in data.loops], data.period, t,
                       data.method, lam)
    return [spectral(a, omega, lag) for a in acts] if lag > 0 else acts


def fit(data: LoopSet, use: list[int], options: FitOptions) -> Fit:
    """Fit the basis loop(s) to the loops with indices ``use``."""
    from scipy.optimize import least_squares

    y = np.concatenate([data.loops[i].force for i in use])

    def solve(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, list]:
        delay, lam, lag = _unpack(theta, options)
        acts = _activations(data, options, delay, lam, lag)
        X = np.vstack([_columns(data.loops[i], acts[i], options) for i in use])
        beta, *_ = np.linalg.lstsq(X, y, rcond=None)
        return y - X @ beta, beta, X, acts

    theta0, lo, hi = _start(data, options)
    at_bound: dict[str, str] = {}
    if theta0.size:
        res = least_squares(lambda th: solve(th)[0], theta0, bounds=(lo, hi), x_scale="jac",
                            diff_step=1e-4)
        theta = res.x
        at_bound = _at_bounds(theta, lo, hi, options)
    else:
        theta = theta0
    resid, beta, X, acts = solve(theta)
    names = parameter_names(options)
    dof = max(y.size - X.shape[1] - theta.size, 1)
    cov = np.linalg.pinv(X.T @ X) * float(resid @ resid) / dof
    params = dict(zip(names, map(float, beta), strict=True))
    stderr = dict(zip(names, map(float, np.sqrt(np.clip(np.diag(cov), 0, None))), strict=True))
    delay, lam, lag = _unpack(theta, options)
    params["delay"] = float(delay)
    if options.summation == "saturating":
        params["saturation"] = float(lam)
    if options.fit_lag or options.lag > 0:
        params["lag"] = float(lag)
    return Fit(params, stderr, acts, float(resid @ resid), at_bound)


def _fitted_names(options: FitOptions) -> list[str]:
    return ([*(["delay"] if options.fit_delay else []),
             *(["saturation"] if options.summation == "saturating" else []),
             *(["lag"] if options.fit_lag else [])])


def _at_bounds(theta: np.ndarray, lo: list, hi: list, options: FitOptions) -> dict[str, str]:
    """Fitted non-linear parameters that end within 1e-6 of the span at a bound."""
    out = {}
    for name, x, a, b in zip(_fitted_names(options), theta, lo, hi, strict=True):
        tol = 1e-6 * (b - a)
        if x - a <= tol or b - x <= tol:
            out[name] = "lower" if x - a <= tol else "upper"
    return out


def _unpack(theta: np.ndarray, options: FitOptions) -> tuple[float, float, float]:
    it = iter(theta)
    delay = float(next(it)) if options.fit_delay else options.delay
    lam = float(np.exp(next(it))) if options.summation == "saturating" else 0.0
    lag = float(np.exp(next(it))) if options.fit_lag else options.lag
    return delay, lam, lag


def _start(data: LoopSet, options: FitOptions) -> tuple[np.ndarray, list, list]:
    theta, lo, hi = [], [], []
    if options.fit_delay:  # an onset delay of up to a quarter cycle either way
        theta.append(options.delay)
        lo.append(-0.25 * data.period)
        hi.append(0.25 * data.period)
    if options.summation == "saturating":  # ln λ
        lo.append(np.log(SATURATION_BOUNDS[0]))
        hi.append(np.log(SATURATION_BOUNDS[1]))
        theta.append(np.clip(np.log(max(options.saturation, 1e-300)), lo[-1], hi[-1]))
    if options.fit_lag:  # ln τ; from 5 % of the period unless a lag is given
        lo.append(np.log(LAG_BOUNDS[0] * data.period))
        hi.append(np.log(LAG_BOUNDS[1] * data.period))
        start = options.lag if options.lag > 0 else 0.05 * data.period
        theta.append(np.clip(np.log(start), lo[-1], hi[-1]))
    return np.asarray(theta, dtype=float), lo, hi


def predict(data: LoopSet, index: int, result: Fit, options: FitOptions) -> np.ndarray:
    names = parameter_names(options)
    beta = np.array([result.params[n] for n in names])
    return _columns(data.loops[index], result.activation[index], options) @ beta


def leave_one_out(data: LoopSet, options: FitOptions, progress=None) -> list[Fold]:
    """One fold per loop: fit on the others, predict it, score it against two baselines."""
    n = len(data.loops)
    if n < 2:
        raise ValueError("leave-one-out needs at least two loops")
    folds = []
    for i in range(n):
        result = fit(data, [j for j in range(n) if j != i], options)
        pred = predict(data, i, result, options)
        loop = data.loops[i]
        folds.append(Fold(i, result, pred, pearson_r(loop.force, pred),
                          data.work_factor * net_work(loop.length, loop.force),
                          data.work_factor * net_work(loop.length, pred),
                          baselines(data, i)))
        if progress:
            progress()
    return folds




@dataclass(frozen=True)
class FoldSpread:
    """The bootstrap spread of one fold's scores (``Spread`` of r, of the measured and of
    the predicted net work) and the central ``BAND`` of its predicted force per phase
    (``band``: 2 × phases, low and high)."""

    r: Spread
    work_measured: Spread
    work_predicted: Spread
    band: np.ndarray


def bootstrap(data: LoopSet, folds: list[Fold], options: FitOptions, count: int, seed: int,
              progress=None) -> list[FoldSpread]:
    """Every fold recomputed on ``count`` bootstrap draws of the loops' kept cycles
    (``data.bootstrap``; loop i is stream i): each draw replaces every loop by the mean of
    its drawn cycles, refits all loops but the held-out one and predicts it. The phase
    grid, lengths, amplitudes, spikes and a measured activation stay those of all cycles;
    fitted non-linear parameters start from the fold's own fit. A loop of one cycle
    contributes no spread."""
    if count < 2:
        raise ValueError(f"a bootstrap needs at least two draws, got {count}")
    drawn = [draws(lp.kept_cycles(), count, seed, i) for i, lp in enumerate(data.loops)]
    n = len(data.loops)
    values = [{"r": [], "work_measured": [], "work_predicted": [], "predicted": []}
              for _ in folds]
    starts = [_started_at(options, fold.fit) for fold in folds]  # the same for every draw
    for d in range(count):
        sample = replace(data, loops=tuple(replace(lp, force=rows[d], cycles=None)
                                           for lp, rows in zip(data.loops, drawn,
                                                               strict=True)))
        for fold, v, start in zip(folds, values, starts, strict=True):
            i = fold.held_out
            pred = predict(sample, i, fit(sample, [j for j in range(n) if j != i], start),
                           start)
            loop = sample.loops[i]
            v["r"].append(pearson_r(loop.force, pred))
            v["work_measured"].append(data.work_factor * net_work(loop.length, loop.force))
            v["work_predicted"].append(data.work_factor * net_work(loop.length, pred))
            v["predicted"].append(pred)
        if progress:
            progress()
    return [FoldSpread(spread(v["r"]), spread(v["work_measured"]),
                       spread(v["work_predicted"]), band(v["predicted"]))
            for v in values]


def _started_at(options: FitOptions, result: Fit) -> FitOptions:
    """``options`` with the fitted non-linear parameters of ``result`` as starting values."""
    p = result.params
    return replace(options,
                   delay=p["delay"] if options.fit_delay else options.delay,
                   saturation=(p["saturation"] if options.summation == "saturating"
                               else options.saturation),
                   lag=p["lag"] if options.fit_lag else options.lag)


def baselines(data: LoopSet, index: int) -> dict[str, dict[str, float]]:
    """Scores of the naive predictions: the mean of the other loops at the same phase
    ("mean") and after shifting each by its stimulus-phase difference ("shifted")."""
    loop = data.loops[index]
    others = [lp for j, lp in enumerate(data.loops) if j != index]
    mean = np.mean([lp.force for lp in others], axis=0)
    shifted = np.mean([shift(lp.phase, lp.force, loop.stimulus_phase - lp.stimulus_phase)
                       for lp in others], axis=0)
    out = {}
    for name, pred in (("mean", mean), ("shifted", shifted)):
        r = pearson_r(loop.force, pred) if np.ptp(pred) > 0 else float("nan")
        out[name] = {"r": r, "work": data.work_factor * net_work(loop.length, pred)}
    return out


def shift(phase: np.ndarray, values: np.ndarray, by: float) -> np.ndarray:
    """``values(φ − by)`` on the same periodic grid (linear interpolation)."""
    period = 2 * np.pi
    return np.interp(np.mod(phase - by, period), phase, values, period=period)


def half_activation_window(phase: np.ndarray, a: np.ndarray) -> tuple[float, float]:
    """(φ_A, φ_B): where a rises through and falls back through half its own maximum — the
    switching phases of the instantaneous splice that stands for a graded activation."""
    level = 0.5 * float(np.max(a))
    above = a >= level
    rise = np.flatnonzero(above & ~np.roll(above, 1))
    fall = np.flatnonzero(~above & np.roll(above, 1))
    if rise.size != 1 or fall.size != 1:
        raise ValueError("the activation does not cross half its maximum exactly twice")

    def crossing(k: int) -> float:  # interpolate between samples k−1 and k
        j = k - 1
        a0, a1 = a[j], a[k]
        step = 2 * np.pi / phase.size
        return float(np.mod(phase[j] + step * (level - a0) / (a1 - a0), 2 * np.pi))

    return crossing(int(rise[0])), crossing(int(fall[0]))
