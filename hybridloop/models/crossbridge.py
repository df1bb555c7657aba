"""The Walcott (2014) crossbridge ensemble as a ``Model``: protocols in, a ``Trace`` out.

Units are the model's: time 1/k_a, length one power stroke d, force k·d per motor. The
stimulus is the coupling strength ε (a constant, a pulse train between two levels, or a
sampled ε(t)). Each time step ``[t_m, t_{m+1}]`` (see ``kernels/crossbridge.py``):

- attached strains follow the imposed length exactly, ``x = a + L(t)``; the detachment of
  step m is decided at the strain of the step's end, ``x(t_{m+1})`` (the length change is
  applied before the transitions);
- a detached motor attaches with the exact probability ``1 - exp(-∫β dt)`` over the step,
  β held at its start-of-step neighbours; ∫β dt is exact for piecewise-constant ε (steps
  that contain a switch of a pulse train are split at the switch) and the midpoint rule
  otherwise;
- the sample at ``t_{m+1}`` reports the state after step m: ``force`` = (1/N) Σ (x+1) s,
  ``attached`` = (1/N) Σ s and ``mean_strain`` = the mean x of attached motors.

The time-step error is first order in dt (neighbours frozen over a step, one transition
per motor per step); ``tests/test_crossbridge_convergence.py`` measures it.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from ..core.phase import step_count
from ..core.progress import QUIET, Progress
from ..core.protocol import ConstantStimulus, IsometricLength, Length, Stimulus
from ..core.random import seed_key
from ..core.runtime import KernelCache, init_taichi, taichi_config
from ..core.trace import Trace
from .base import Model
from .crossbridge_engine import CrossbridgeEngine, TaichiEngine
from .lattice import LatticeParams

BLOCK = 256  # steps whose tables travel to the engine at once


@dataclass(frozen=True)
class CrossbridgeParams(LatticeParams):
    """The lattice's physics (``LatticeParams``: N, C, D, E, K, distance, groups, equilibrate;
    the paper's Methods) and the Monte Carlo's run options."""

    chain: int = 0  # sites per periodic chain; 0: one ring per group
    initial: str = "rest"  # "rest": all detached; "equilibrated": the isometric pre-run first
    decimate: int = 1  # keep every k-th sample
    engine: str = "taichi"  # or "numpy" (the vectorised twin)

    def kernel_config(self):
        from ..kernels.crossbridge import KernelConfig

        return KernelConfig(n=self.n, C=self.C, D=self.D, E=self.E, K=self.K,
                            chain=self.chain, gaps=self.distance == "gaps",
                            groups=self.groups, block=BLOCK)


def attach_tables(stimulus: Stimulus, first_step: int, dt: float, steps: int,
                  C: int) -> np.ndarray:
    """``p[m, k] = 1 - exp(-∫ ε(t)^{k/C} dt)`` over the step ``[s dt, (s+1) dt]``,
    ``s = first_step + m``.

    β(i, j, ε) = ε^{k/C} with ``k = max(0, min(i,C) + min(j,C) - C)`` covers the five cases.
    Times are integer multiples of dt, so a run split into pieces sees the same values.
    """
    powers = np.arange(C + 1) / C
    starts = dt * (first_step + np.arange(steps))
    t0 = starts[0] if steps else dt * first_step
    eps = np.asarray(stimulus(starts + 0.5 * dt), dtype=float)
    hazard = dt * np.power(eps[:, None], powers[None, :])
    switches = stimulus.switch_times(t0, t0 + dt * steps)
    for m in np.unique(np.floor((switches - t0) / dt).astype(int)):
        if 0 <= m < steps:
            hazard[m] = _split_hazard(stimulus, starts[m], dt, switches, powers)
    return -np.expm1(-hazard)


def _split_hazard(stimulus: Stimulus, start: float, dt: float, switches: np.ndarray,
                  powers: np.ndarray) -> np.ndarray:
    inside = switches[(switches > start) & (switches < start + dt)]
    edges = np.concatenate([[start], inside, [start + dt]])
    mids = 0.5 * (edges[1:] + edges[:-1])
    eps = np.asarray(stimulus(mids), dtype=float)
    return np.sum(np.diff(edges)[:, None] * np.power(eps[:, None], powers[None, :]), axis=0)


class CrossbridgeRun:
    """One ensemble advanced in time; ``advance`` may be called repeatedly (continuation).

    The random stream of step m is keyed by (seed, m, motor), so a run split into several
    ``advance`` calls equals one long call.
    """

    def __init__(self, params: CrossbridgeParams, seed: int, dt: float, *,
                 arch: str | None = None, threads: int | None = None):
        self.params, self.dt, self.seed = params, float(dt), int(seed)
        self.engine = make_engine(params.kernel_config(), params.engine, arch=arch,
                                  threads=threads)
        self.key = seed_key(seed)
        self.step_index = 0
        self._stash = (np.zeros(params.n, dtype=np.uint8), np.zeros(params.n))
        self._acquire()

    def _acquire(self) -> None:
        """Make the (possibly shared, cached) engine hold this run's state."""
        engine = self.engine
        previous = engine.owner() if engine.owner is not None else None
        if previous is self:
            return
        if previous is not None:
            previous._stash = engine.state()
        engine.owner = weakref.ref(self)
        engine.load(*self._stash)
        self._stash = None

    def use_stream(self, purpose: int) -> None:
        """Draw from the seed's stream ``purpose`` from now on (0: the run, 1: equilibration;
        the flow chart gives each of its protocols its own)."""
        self.key = seed_key(self.seed, purpose=purpose)

    @property
    def t(self) -> float:
        return self.step_index * self.dt

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(attached flags, anchors a = x - L) of every motor."""
        self._acquire()
        return self.engine.state()

    def load(self, flags: np.ndarray, anchor: np.ndarray) -> None:
        self._acquire()
        self.engine.load(flags, anchor)

    def equilibrate(self, length: float, eps: float, duration: float,
                    progress: Progress = QUIET) -> Trace:
        """Isometric run at (length, ε) for ``duration`` on a separate random stream; the
        clock is then reset to zero. Returns the pre-run's trace."""
        self.use_stream(purpose=1)
        trace = self.advance(IsometricLength(length), ConstantStimulus(eps), duration,
                             progress=progress, label="equilibrate")
        self.use_stream(purpose=0)
        self.step_index = 0
        return trace

    def advance(self, length: Length, stimulus: Stimulus, t_stop: float,
                progress: Progress = QUIET, label: str = "crossbridge") -> Trace:
        """Step from ``self.t`` until ``t_stop`` (rounded up to whole steps); the trace holds
        the sample at the current time and every ``decimate``-th one after it."""
        p, dt = self.params, self.dt
        total = max(0, step_count(t_stop - self.t, dt))
        first = self.step_index
        flags, anchor = self.state()
        self.engine.key = self.key
        attached = (flags == 1).reshape(p.groups, -1)
        start = np.stack([attached.sum(axis=1),
                          np.where(attached, anchor.reshape(p.groups, -1), 0.0).sum(axis=1)],
                         axis=-1)
        obs = [start[None].astype(float)]
        with progress.task(f"{label} (N = {p.n:,})", total=total) as advance:
            done = 0
            while done < total:
                k = min(BLOCK, total - done)
                t_end = dt * (self.step_index + np.arange(1, k + 1))
                l_end = np.asarray(length(t_end), dtype=float)
                rate = (dt / p.K) * np.exp(-p.E * (1.0 + l_end))
                tables = attach_tables(stimulus, self.step_index, dt, k, p.C)
                obs.append(self.engine.run(self.step_index, tables, l_end, rate))
                self.step_index += k
                done += k
                advance(k)
        sums = np.concatenate(obs)[::p.decimate]  # (samples, groups, 2)
        t = dt * (first + np.arange(0, total + 1)[::p.decimate])
        lengths = np.asarray(length(t), dtype=float)
        force, attached, strain = _observables(sums.sum(axis=1), lengths, p.n)
        extra = {"attached": attached, "mean_strain": strain}
        if p.groups > 1:  # each group: an independent sub-ensemble of n/groups motors
            for g in range(p.groups):
                force_g, attached_g, _ = _observables(sums[:, g], lengths, p.n // p.groups)
                extra[f"force_g{g}"] = force_g
                extra[f"attached_g{g}"] = attached_g
        return Trace(t, lengths, np.asarray(stimulus(t), dtype=float), force, extra=extra)


def _observables(sums: np.ndarray, lengths: np.ndarray, n: int):
    """(tension, attached fraction, mean strain of attached motors) from (Σ s, Σ s·a)."""
    count, sa = sums[:, 0], sums[:, 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        strain = np.where(count > 0, sa / np.maximum(count, 1), np.nan) + lengths
    return (sa + (lengths + 1.0) * count) / n, count / n, strain


def make_engine(config, engine: str = "taichi", *, arch: str | None = None,
                threads: int | None = None) -> CrossbridgeEngine:
    """The Taichi engine (default) or the NumPy twin for a ``KernelConfig``."""
    if engine == "numpy":
        from .crossbridge_numpy import NumpyEngine

        return NumpyEngine(config)
    current = taichi_config()
    if current is None or (arch and arch != current.arch) or (
            threads and threads != current.threads):
        init_taichi(arch=arch, threads=threads, default_fp="f64")
    return _ENGINES.get(config, TaichiEngine)


_ENGINES = KernelCache(keep=4)  # fields are never freed: a few configs at most


class CrossbridgeModel(Model):
    """N motors on a lattice with neighbour-coupled attachment (Walcott 2014).

    ``simulate`` starts from the state named by ``params.initial`` and returns a trace with
    the extra columns ``attached`` and ``mean_strain``.
    """

    def __init__(self, params: CrossbridgeParams | None = None, *, arch: str | None = None,
                 threads: int | None = None):
        self.params = params or CrossbridgeParams()
        self.arch, self.threads = arch, threads

    @classmethod
    def from_scenario(cls, scenario) -> CrossbridgeModel:
        spec = scenario["model"]
        fields = {k: spec[k] for k in CrossbridgeParams.__dataclass_fields__ if k in spec}
        return cls(CrossbridgeParams(**fields), arch=scenario["run"].get("arch"))

    def new_run(self, seed: int, dt: float) -> CrossbridgeRun:
        """A continuation run (``models.base.EnsembleRun``) of this model: what the flow
        chart drives, one per replica and protocol."""
        return CrossbridgeRun(self.params, seed, dt, arch=self.arch)

    def start(self, length: Length, stimulus: Stimulus, *, dt: float, seed: int = 0,
              progress: Progress = QUIET) -> CrossbridgeRun:
        """A run at t = 0 in the documented initial state (equilibrated at L(0), ε(0))."""
        run = CrossbridgeRun(self.params, seed, dt, arch=self.arch, threads=self.threads)
        if self.params.initial == "equilibrated" and self.params.equilibrate > 0:
            run.equilibrate(float(length(0.0)), float(stimulus(0.0)), self.params.equilibrate,
                            progress=progress)
        return run

    def simulate(self, length: Length, stimulus: Stimulus, *, t_stop: float, dt: float,
                 seed: int = 0, progress: Progress = QUIET) -> Trace:
        run = self.start(length, stimulus, dt=dt, seed=seed, progress=progress)
        return run.advance(length, stimulus, t_stop, progress=progress)


def crossbridge_model(scenario) -> CrossbridgeModel:
    """Model factory of ``[model] type = "crossbridge"``."""
    return CrossbridgeModel.from_scenario(scenario)
