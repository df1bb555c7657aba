"""NumPy implementations of the crossbridge rules: a vectorised twin of the Taichi step and a
slow, obviously-correct loop version.

``NumpyEngine`` applies exactly the kernel's rules (``kernels/crossbridge.py``) with the same
counter-based random streams, so for one seed it reproduces the kernel's attached states
(bit for bit, up to last-ulp differences of libm's exp/log/cos that would have to fall on a
decision threshold) and its tension to rounding. It is the benchmark's baseline and the
reference of the kernel tests.

``reference_simulate`` is written independently of both: per motor and per step in plain
Python, neighbours searched without a cap, the five cases of β spelled out as in the
paper's Methods, strains advanced by ``x += ΔL`` and NumPy's own random generator. It
agrees with the others only statistically, and only small ensembles are affordable.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.phase import step_count
from ..core.random import LOW32, STREAM_DECIDE, STREAM_STRAIN, TWO_M32, counter_hash
from ..kernels.crossbridge import KernelConfig
from .crossbridge_engine import CrossbridgeEngine


class NumpyEngine(CrossbridgeEngine):
    """Vectorised NumPy state and step with the kernel's rules and random streams."""

    def __init__(self, config: KernelConfig):
        self.config = config
        self.flags = np.zeros(config.n, dtype=np.uint8)
        self.anchor = np.zeros(config.n)
        self.boltz = np.ones(config.n)
        self.key = 0
        self.owner = None  # the CrossbridgeRun whose state is loaded (weak reference)

    def load(self, flags: np.ndarray, anchor: np.ndarray) -> None:
        self.flags = np.asarray(flags, dtype=np.uint8).copy()
        self.anchor = np.asarray(anchor, dtype=float).copy()
        self.boltz = np.exp(-self.config.E * self.anchor)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.flags.copy(), self.anchor.copy()

    def run(self, first_step: int, p_att: np.ndarray, length: np.ndarray,
            rate: np.ndarray) -> np.ndarray:
        """Steps ``first_step ...`` with per-step tables; (Σ s, Σ s·a) per group after each,
        shape (steps, groups, 2)."""
        groups = self.config.groups
        obs = np.empty((length.size, groups, 2))
        for k in range(length.size):
            self._step(first_step + k, p_att[k], length[k], rate[k])
            attached = (self.flags == 1).reshape(groups, -1)
            obs[k, :, 0] = attached.sum(axis=1)
            obs[k, :, 1] = np.where(attached, self.anchor.reshape(groups, -1), 0.0).sum(axis=1)
        return obs

    def neighbour_exponent(self, attached: np.ndarray) -> np.ndarray:
        """``k = max(0, min(i, C) + min(j, C) - C)`` of every site from the flags.

        The distance to the nearest attached site on the left is the site's column minus a
        running maximum of attached columns, on each chain extended by the C sites that
        precede it periodically; the right side is the same on the reversed chains.
        """
        cfg = self.config
        grid = attached.reshape(-1, cfg.chain_length)
        shift = 1 if cfg.gaps else 0
        i = np.minimum(_left_distance(grid, cfg.C) - shift, cfg.C)
        j = np.minimum(_left_distance(grid[:, ::-1], cfg.C)[:, ::-1] - shift, cfg.C)
        return np.maximum(0, i + j - cfg.C).ravel()

    def _uniforms(self, step: int) -> np.ndarray:
        n = self.config.n
        z = counter_hash(self.key, step, STREAM_DECIDE, np.arange((n + 1) // 2))
        pair = np.empty(2 * z.size, dtype=np.uint64)
        pair[0::2] = z >> np.uint64(32)
        pair[1::2] = z & LOW32
        return pair[:n].astype(float) * TWO_M32

    def _step(self, step: int, p_att: np.ndarray, length: float, rate: float) -> None:
        cfg = self.config
        attached = self.flags == 1
        u = self._uniforms(step)
        h = rate * self.boltz
        threshold = np.where(attached, h, p_att[self.neighbour_exponent(attached)])
        flip = u < threshold
        band = flip & attached & (u >= h - 0.5 * h * h)
        flip[band] = u[band] < 1.0 - np.exp(-h[band])
        born = np.flatnonzero(flip & ~attached)
        if born.size:
            w = counter_hash(self.key, step, STREAM_STRAIN, born)
            u1 = ((w & LOW32).astype(float) + 1.0) * TWO_M32
            u2 = (w >> np.uint64(32)).astype(float) * TWO_M32
            x = (1.0 / cfg.D**0.5) * np.sqrt(-2.0 * np.log(u1)) * np.cos(6.283185307179586 * u2)
            self.anchor[born] = x - length
            self.boltz[born] = np.exp(-cfg.E * self.anchor[born])
        self.flags = (attached ^ flip).astype(np.uint8)


def _left_distance(grid: np.ndarray, C: int) -> np.ndarray:
    """Distance (1..C, or C + 1 for none within C) to the nearest attached site on the left."""
    m = grid.shape[1]
    extended = np.concatenate([grid[:, m - C:], grid], axis=1)
    columns = np.arange(m + C, dtype=np.int32)
    last = np.maximum.accumulate(np.where(extended, columns, -(C + 1)), axis=1)
    return np.minimum(columns[C:] - last[:, C - 1:m + C - 1], C + 1)


def beta_cases(i: float, j: float, eps: float, C: int) -> float:
    """β(i, j, ε): the five cases of the paper's Methods, literally."""
    if i + j <= C:
        return 1.0
    if i < C and j < C:
        return eps ** ((i + j - C) / C)
    if i < C <= j:
        return eps ** (i / C)
    if j < C <= i:
        return eps ** (j / C)
    return eps


def _distance(flags: list[int], q: int, direction: int, gaps: bool) -> float:
    """Distance from site q to the nearest attached site (whole periodic chain searched)."""
    m = len(flags)
    for d in range(1, m):
        if flags[(q + direction * d) % m]:
            return d - 1 if gaps else d
    return math.inf


def reference_simulate(config: KernelConfig, length, stimulus, *, t_stop: float, dt: float,
                       seed: int = 0) -> dict[str, np.ndarray]:
    """Slow per-motor simulation (small ``n`` only); returns t, force and attached arrays.

    Same model and step semantics as the kernel: in each step the length change is applied
    to attached motors first, then every motor's transition is decided from the state at
    the start of the step with ε at the step's midpoint; observations follow the step.
    """
    rng = np.random.default_rng(seed)
    m = config.chain_length
    chains = [[0] * m for _ in range(config.n // m)]
    strain = [[0.0] * m for _ in range(config.n // m)]
    steps = step_count(t_stop, dt)
    t = dt * np.arange(steps + 1)
    force, attached = np.zeros(steps + 1), np.zeros(steps + 1)
    for s in range(steps):
        d_length = float(length(t[s + 1]) - length(t[s]))
        eps = float(stimulus(t[s] + 0.5 * dt))
        for c, flags in enumerate(chains):
            old = list(flags)
            for q in range(m):
                if old[q]:
                    strain[c][q] += d_length
                    g = math.exp(-config.E * (strain[c][q] + 1.0)) / config.K
                    if rng.random() < 1.0 - math.exp(-g * dt):
                        flags[q] = 0
                else:
                    i = _distance(old, q, -1, config.gaps)
                    j = _distance(old, q, +1, config.gaps)
                    if rng.random() < 1.0 - math.exp(-beta_cases(i, j, eps, config.C) * dt):
                        flags[q] = 1
                        strain[c][q] = rng.normal(0.0, 1.0 / math.sqrt(config.D))
        on = [(x + 1.0) for fl, xs in zip(chains, strain, strict=True)
              for f, x in zip(fl, xs, strict=True) if f]
        force[s + 1] = sum(on) / config.n
        attached[s + 1] = len(on) / config.n
    return {"t": t, "force": force, "attached": attached}
