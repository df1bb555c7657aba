"""Step plans of the mean-field batch and its result: plain data, imported by the NumPy and
Taichi integrators alike.

A plan is the list of steps of one trajectory: equal steps no longer than ``dt`` over
[t0, t1], with extra boundaries at every switch of the stimulus (segment-exact stepping, ε
constant inside a step: the midpoint value), and a flag per step telling whether it ends on
the uniform sample grid. ``BatchOut`` is what an integration of a batch returns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.phase import steps_for
from ...core.protocol import Stimulus


@dataclass(frozen=True)
class Plan:
    """The steps of one trajectory."""

    t: np.ndarray  # step starts
    h: np.ndarray  # step lengths
    eps: np.ndarray  # ε inside each step
    sample: np.ndarray  # bool: the step ends on the uniform grid

    @property
    def steps(self) -> int:
        return self.t.size


def make_plan(stimulus: Stimulus, t0: float, t1: float, dt: float, samples: int = 0) -> Plan:
    """Equal steps <= dt over [t0, t1], split at the stimulus's switches.

    Every step on the uniform grid is sampled; with ``samples`` = n, the grid holds the n
    times t0 + (t1 − t0)(k + 1)/n and only steps ending there are sampled.
    """
    n = steps_for(t1 - t0, dt)
    if samples:
        n = samples * -(-n // samples)
    grid = t0 + (t1 - t0) * np.arange(n + 1) / n
    switches = np.asarray(stimulus.switch_times(t0, t1), dtype=float)
    tol = 1e-9 * max(1.0, abs(t1))
    inside = switches[(switches > t0 + tol) & (switches < t1 - tol)]
    if inside.size:
        near = np.min(np.abs(grid[:, None] - inside[None, :]), axis=0) <= tol
        inside = inside[~near]
    edges = np.sort(np.concatenate([grid, inside]))
    on_grid = np.isin(edges, grid[::n // samples] if samples else grid)
    mids = 0.5 * (edges[1:] + edges[:-1])
    eps = np.asarray(stimulus(mids), dtype=float)
    return Plan(edges[:-1], np.diff(edges), eps, on_grid[1:])


@dataclass
class BatchOut:
    """The result of one integration of a batch (``batch.integrate``)."""

    X: np.ndarray  # (dim, batch) end states
    work: np.ndarray  # (batch,) −∫F dL over the plan
    force: list[np.ndarray]  # per column: tension after every sampled step
    attached: list[np.ndarray]
    states: np.ndarray | None = None  # (samples, dim): column 0 after every sampled step
    defect: float = 0.0  # largest invariant defect of a Lawson step before its projection
