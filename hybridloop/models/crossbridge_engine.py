"""Crossbridge engines: the one interface the Taichi kernel and its NumPy twin share.

An engine holds the state of one ensemble (attached flags and anchors of every motor) and
advances it by per-step tables computed on the host (``attach_tables``: attachment
probabilities of the β cases at each step's ε; the length; the detachment rate scale).
``CrossbridgeRun`` drives an engine; several runs may share one cached engine, the
``owner`` weak reference telling whose state is loaded.
"""

from __future__ import annotations

import abc

import numpy as np

from ..core.runtime import padded


class CrossbridgeEngine(abc.ABC):
    """Contract of a crossbridge engine.

    Attributes: ``config`` (the frozen ``KernelConfig`` it was built for), ``key`` (the
    64-bit random-stream key, ``core.random.seed_key``), ``owner`` (weak reference to the
    ``CrossbridgeRun`` whose state is loaded, or None).

    - ``load(flags, anchor)`` replaces the state (flags uint8 0/1, anchors a = x − L);
    - ``state()`` returns copies of both;
    - ``run(first_step, p_att, length, rate)`` advances ``length.size`` steps numbered from
      ``first_step`` (the step number is part of every random draw) and returns, after each
      step and for each group, (Σ attached, Σ attached·anchor): shape (steps, groups, 2).
      Two engines with the same config, key and state return the same sums.
    """

    config: object
    key: int = 0
    owner: object = None

    @abc.abstractmethod
    def load(self, flags: np.ndarray, anchor: np.ndarray) -> None:
        """Replace the ensemble's state."""

    @abc.abstractmethod
    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(attached flags, anchors) of every motor."""

    @abc.abstractmethod
    def run(self, first_step: int, p_att: np.ndarray, length: np.ndarray,
            rate: np.ndarray) -> np.ndarray:
        """Advance and return the per-step, per-group sums."""


class TaichiEngine(CrossbridgeEngine):
    """Host side of ``kernels.crossbridge.CrossbridgeKernel``: tables in, sums out."""

    def __init__(self, config):
        from ..kernels.crossbridge import CrossbridgeKernel

        self.config = config
        self.kernel = CrossbridgeKernel(config)
        self.buf = 0  # which half of the double-buffered global state is current
        self.key = 0
        self.owner = None

    def load(self, flags: np.ndarray, anchor: np.ndarray) -> None:
        self.kernel.load(self.buf, np.ascontiguousarray(flags, dtype=np.uint8),
                         np.ascontiguousarray(anchor, dtype=np.float64))

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        flags = np.empty(self.config.n, dtype=np.uint8)
        anchor = np.empty(self.config.n)
        self.kernel.store(self.buf, flags, anchor)
        return flags, anchor

    def run(self, first_step: int, p_att: np.ndarray, length: np.ndarray,
            rate: np.ndarray) -> np.ndarray:
        from ..kernels.crossbridge import LAUNCH_STEPS, threshold_tables

        k = length.size
        block = self.config.block
        kern = self.kernel
        kern.key[None] = self.key
        p_att, rate = threshold_tables(self.config, p_att, rate)
        kern.p_att.from_numpy(padded(p_att, (block, *p_att.shape[1:])))
        kern.length.from_numpy(padded(length, (block,)))
        kern.rate.from_numpy(padded(rate, (block, *rate.shape[1:])))
        done = 0
        while done < k:
            steps = min(LAUNCH_STEPS, k - done)
            kern.advance(first_step + done, done, steps, self.buf)
            self.buf = 1 - self.buf
            done += steps
        return kern.obs.to_numpy()[:k].copy()  # (steps, groups, 2)



