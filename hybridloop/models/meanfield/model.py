"""The mean-field crossbridge sarcomere as a ``Model`` and as a switched system.

``MeanfieldModel`` has the Monte Carlo's interface where the workflows use it: ``simulate``
(a trace from the equilibrated state), ``new_run`` (continuation runs with ``equilibrate``,
``state``, ``load`` and ``advance``, as ``CrossbridgeRun``: the flow chart runs on it) and
``system`` (modes = stimulus levels ε, switching planes at a pulse train's φ_A and φ_B,
identity jumps: the state is continuous at a switch). Deterministic: a seed is accepted
and ignored, so one replica carries the whole answer. Initial state: the isometric steady
state at L(0) and ε(0) (an all-detached lattice has no gaps to describe).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...core.errors import HybridloopError
from ...core.phase import steps_for
from ...core.progress import QUIET, Progress
from ...core.protocol import ConstantStimulus, IsometricLength, Length, SineLength, Stimulus
from ...core.trace import Trace
from ...loops.basis import SampledBasis
from ...switched.modes import Mode
from ...switched.system import SwitchedSystem, system_for_stimulus
from ..base import SwitchedModel
from .batch import integrate
from .plans import BatchOut, Plan, make_plan
from .rhs import RK4_STABLE, Lattice, MeanfieldParams, anchor_grid, bernoulli_state


def length_range(length: Length, t_stop: float = 0.0) -> tuple[float, float]:
    """(min L, max L) a protocol reaches (sine: offset ± amplitude)."""
    if isinstance(length, SineLength):
        return length.offset - length.amplitude, length.offset + length.amplitude
    if isinstance(length, IsometricLength):
        return length.offset, length.offset
    t = np.linspace(0.0, max(t_stop, 1.0), 4097)
    values = np.asarray(length(t), dtype=float)
    return float(values.min()), float(values.max())


# the step of each integrator (docs/meanfield.md §4): Lawson's is set by accuracy (force
# within ~1e-4 of dt → 0), RK4's by the stability of the fastest split of long gaps
DT_DEFAULTS = {"lawson": 0.1, "rk4": 0.01}


@dataclass(frozen=True, eq=False)
class MeanfieldMode(Mode):
    """One stimulus level ε of the mean-field lattice (NumPy reference right-hand side)."""

    name: str
    lattice: Lattice
    eps: float

    @property
    def dim(self) -> int:  # type: ignore[override]
        return self.lattice.dim

    def rhs(self, t, x, L, v):
        return self.lattice.rhs(x, L, self.eps)

    def force(self, t, x, L, v):
        return float(self.lattice.tension(np.asarray(x)[:, None], L)[0])


@dataclass(frozen=True, eq=False)
class MeanfieldSystem(SwitchedSystem):
    """A switched system that remembers its lattice and stimulus (for the batch integrator)."""

    lattice: Lattice | None = None
    stimulus: Stimulus | None = None


class MeanfieldModel(SwitchedModel):
    """N → ∞ limit of the crossbridge lattice (see ``hybridloop.models.meanfield.rhs``)."""

    def __init__(self, params: MeanfieldParams | None = None, *,
                 reach: tuple[float, float] = (0.0, 0.0), engine: str = "taichi",
                 arch: str | None = None, threads: int | None = None):
        self.params = params or MeanfieldParams()
        self.reach, self.engine = reach, engine
        self.arch, self.threads = arch, threads
        self._lattices: dict = {}
        self._steady: dict = {}

    # ------------------------------------------------------------------ lattices, states
    def lattice(self, l_min: float, l_max: float) -> Lattice:
        """The lattice whose anchor grid covers [l_min, l_max] and the model's reach."""
        lo, hi = min(l_min, self.reach[0]), max(l_max, self.reach[1])
        anchors = anchor_grid(self.params, lo, hi)
        key = (anchors[0], anchors.size)
        if key not in self._lattices:
            self._lattices[key] = Lattice(self.params, anchors)
        return self._lattices[key]

    def lattice_for(self, length: Length, t_stop: float = 0.0) -> Lattice:
        return self.lattice(*length_range(length, t_stop))

    def steady_state(self, lat: Lattice, eps: float, L: float) -> np.ndarray:
        """The isometric steady state at (ε, L): relaxation, then Newton on f(x) = 0."""
        key = (id(lat), float(eps), float(L))
        if key not in self._steady:
            from .steady import steady_state

            guess = bernoulli_state(lat, 0.3, L)
            self._steady[key] = steady_state(lat, guess, eps, L, relax=self._relax)
        return self._steady[key].copy()

    def _relax(self, lat: Lattice, X: np.ndarray, eps: float, L: float, duration: float):
        """Isometric relaxation towards the steady state (RK4: at a stable step)."""
        dt = self.dt_default
        if self.params.integrator == "rk4":
            dt = min(dt, (RK4_STABLE - 0.2) / (eps * self.params.max_gap + 3.0))  # a margin
        plan = make_plan(ConstantStimulus(eps), 0.0, duration, dt)
        return self.integrate(lat, X, [plan], [IsometricLength(L)]).X[:, 0]

    @property
    def dt_default(self) -> float:
        return DT_DEFAULTS[self.params.integrator]

    def integrate(self, lat: Lattice, X: np.ndarray, plans: list[Plan], lengths: list[Length],
                  *, keep_states: bool = False, arch: str | None = None,
                  threads: int | None = None) -> BatchOut:
        """``batch.integrate`` with this model's engine, integrator, arch and threads
        (``arch``/``threads``: overrides)."""
        return integrate(lat, X, plans, lengths, engine=self.engine,
                         method=self.params.integrator, arch=arch or self.arch,
                         threads=threads or self.threads, keep_states=keep_states)

    # ------------------------------------------------------------------ Model contract
    def simulate(self, length: Length, stimulus: Stimulus, *, t_stop: float, dt: float,
                 seed: int = 0, progress: Progress = QUIET) -> Trace:
        """A trace every dt from the isometric steady state at (L(0), ε(0))."""
        run = self.new_run(seed, dt, length_range(length, t_stop))
        run.equilibrate(float(length(0.0)), float(stimulus(0.0)), 0.0)
        return run.advance(length, stimulus, t_stop)

    def new_run(self, seed: int, dt: float,
                reach: tuple[float, float] | None = None) -> MeanfieldRun:
        lat = self.lattice(*(reach or self.reach))
        return MeanfieldRun(self, lat, float(dt))

    # ------------------------------------------------------------------ switched system
    def system(self, length: Length, stimulus: Stimulus) -> MeanfieldSystem:
        lat = self.lattice_for(length)
        base = system_for_stimulus(lambda s, name: MeanfieldMode(name, lat, float(s)), length,
                                   stimulus, "identity")
        return MeanfieldSystem(base.modes, base.length, base.switches, base.guards,
                               base.default_mode, base.omega, lattice=lat, stimulus=stimulus)

    def initial_state(self, system: MeanfieldSystem, t0: float = 0.0) -> np.ndarray:
        """Isometric steady state at L(t0) and the ε of the mode active at t0."""
        mode = system.modes[system.mode_before(t0)]
        return self.steady_state(system.lattice, mode.eps, float(system.length(t0)))

    def level_bases(self, length: SineLength, high: float, low: float
                    ) -> tuple[SampledBasis, SampledBasis]:
        """Basis loops (sampled periodic orbits) at the two stimulus levels."""
        from .orbit import basis_loop

        return tuple(SampledBasis.from_loop(basis_loop(self, length, level), length.amplitude)
                     for level in (high, low))

    def orbit_sampler(self, system: MeanfieldSystem, phase: float, dt: float):
        """Cycles on the batch integrator, Newton by the chord method
        (``orbit.MeanfieldSampler``)."""
        from .orbit import MeanfieldSampler

        return MeanfieldSampler(self, system, phase, dt)

    def cycle_batch(self, systems, t_section=0.0, **options):
        """A work map's cycles in one batch of this model's integrator, iterated to their
        orbits (``orbit.MeanfieldCycles``; options ``steps_per_cycle``, ``arch``,
        ``threads``)."""
        from .orbit import MeanfieldCycles

        return MeanfieldCycles(self, systems, t_section, **options)


@dataclass
class MeanfieldRun:
    """Continuation run with ``CrossbridgeRun``'s interface (what the flow chart uses)."""

    model: MeanfieldModel
    lattice: Lattice
    dt: float
    X: np.ndarray | None = None
    t: float = 0.0
    key: int = 0  # the Monte Carlo's random-stream key: unused here
    extra: dict = field(default_factory=dict)

    def use_stream(self, purpose: int) -> None:
        """The random-stream switch of ``EnsembleRun``: nothing to switch, the model is
        deterministic."""

    def equilibrate(self, length: float, eps: float, duration: float,
                    progress: Progress = QUIET) -> Trace:
        """The isometric steady state at (L, ε); the clock is reset. Returns it as a trace."""
        self.X = self.model.steady_state(self.lattice, eps, length)
        self.t = 0.0
        t = np.array([0.0, 0.5 * duration, duration]) if duration > 0 else np.zeros(1)
        force = float(self.lattice.tension(self.X[:, None], length)[0])
        att = float(self.lattice.attached(self.X[:, None])[0])
        return Trace(t, np.full(t.size, length), np.full(t.size, eps), np.full(t.size, force),
                     extra={"attached": np.full(t.size, att),
                            "mean_strain": np.full(t.size, force / att - 1.0)})

    def state(self) -> tuple[np.ndarray]:
        if self.X is None:
            raise HybridloopError("the mean-field run has no state: equilibrate or load first")
        return (self.X.copy(),)

    def load(self, X: np.ndarray) -> None:
        X = np.asarray(X, dtype=float)
        if X.shape != (self.lattice.dim,):
            raise HybridloopError(f"state of shape {X.shape} does not fit this lattice "
                                  f"({self.lattice.dim},)")
        self.X = X.copy()

    def advance(self, length: Length, stimulus: Stimulus, t_stop: float,
                progress: Progress = QUIET, label: str = "meanfield") -> Trace:
        """Steps of at most dt from ``self.t`` to ``t_stop``; samples every step on the grid."""
        if self.X is None:
            raise HybridloopError("the mean-field run has no state: equilibrate or load first")
        lat = self.lattice
        L0 = float(length(self.t))
        f0 = float(lat.tension(self.X[:, None], L0)[0])
        a0 = float(lat.attached(self.X[:, None])[0])
        if t_stop <= self.t:
            force, att, times = np.array([f0]), np.array([a0]), np.array([self.t])
        else:
            n = steps_for(t_stop - self.t, self.dt)
            t_end = self.t + n * self.dt
            plan = make_plan(stimulus, self.t, t_end, self.dt)
            out = self.model.integrate(lat, self.X, [plan], [length])
            self.X = out.X[:, 0]
            times = self.t + (t_end - self.t) * np.arange(n + 1) / n
            force = np.concatenate([[f0], out.force[0]])
            att = np.concatenate([[a0], out.attached[0]])
            self.t = t_end
        with np.errstate(invalid="ignore", divide="ignore"):
            strain = np.where(att > 0, force / np.where(att > 0, att, 1.0) - 1.0, np.nan)
        return Trace(times, np.asarray(length(times), dtype=float),
                     np.asarray(stimulus(times), dtype=float), force,
                     extra={"attached": att, "mean_strain": strain})


def meanfield_model(scenario) -> MeanfieldModel:
    """Factory of ``[model] type = "crossbridge-meanfield"``."""
    spec = scenario["model"]
    fields = {k: spec[k] for k in MeanfieldParams.__dataclass_fields__ if k in spec}
    length = scenario.data.get("length") and scenario.length_protocol()
    reach = length_range(length) if length is not None else (0.0, 0.0)
    return MeanfieldModel(MeanfieldParams(**fields), reach=reach, engine=spec["engine"],
                          arch=scenario["run"].get("arch"))
