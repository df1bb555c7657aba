"""workloopR's definitions, for labs that compare with it: net power, phase, helpers.

Facts taken from the R package workloopR (ropensci/workloopR, GPL-3; its
``analyze_workloop``, ``read_ddf`` and ``trapezoidal_integration``) and from R ``signal``'s
``filtfilt``; the code here is written from those definitions, not copied.

* **Net power (workloopR).** Per cycle, the velocity is the backward difference of the
  length, ``v_i = M (x_i − x_{i−1}) f_s`` (m/s, ``M = −1`` so that shortening is positive),
  defined from the cycle's second sample on; it is low-pass filtered *within the cycle*
  (2nd-order Butterworth, critical frequency ``vel_bf`` = 0.05 of Nyquist) by R signal's
  ``filtfilt``, which filters forward from a zero state over the samples followed by
  ``2·max(len(a), len(b))`` zeros, then backward from a zero state, so the filtered
  velocity is pulled toward zero at both edges of the cycle. Instantaneous power is
  ``F_i · v̂_i`` (W) and net power its mean over the cycle. It is *not* work × frequency,
  and it can even disagree in sign with the cycle's work (``03_6pulse.ddf``, lo cycle 3).
* **Phase (workloopR).** ``(argmax stim − argmax length) / f_s × f_train``, plus a quarter
  cycle unless measured from the peak (``phase_from_peak``), wrapped to [−50, 50) percent
  of the cycle; it uses the first stimulus sample and the first maximum of the raw length
  in the whole recording, not a per-cycle fit (hybridloop's sine-fit phase, in degrees).
* **Work** is ``−trapezoidal_integration(x, F)`` over a cycle's samples, x in m, F in N:
  the one open-path work of a cycle (``data.cycles``).
* **Peaks.** A length peak is a run of at least ``floor(fs/(4 f)) − 1`` rising samples
  followed by as many falling ones (``find_peaks_runs``), on the length smoothed by a
  2nd-order Butterworth low pass (``data.cycles`` uses SciPy's ``filtfilt``,
  ``workloopr_peaks`` R's).

The functions take any object with the ``Recording`` attributes they read (length, force,
stimulus, sample_rate, si_factors, frequency), so this module does not import
``recording``, which builds on it.
"""

from __future__ import annotations

import functools
import re
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

VELOCITY_FILTER = 0.05  # workloopR's vel_bf: critical frequency, fraction of Nyquist
POWER_DEFINITIONS = ("work", "workloopR")


class Peak(NamedTuple):
    """A length peak: the index of its maximum and the start and end of its run."""

    peak: int
    start: int
    end: int


def find_peaks_runs(x: np.ndarray, runs: int) -> list[Peak]:
    """Peaks as (peak, start, end) indices: at least ``runs`` rising steps then at least
    ``runs`` falling steps (greedy, left to right, non-overlapping); a flat step breaks a
    run; the peak is the first maximum on ``x[start:end + 1]``."""
    steps = np.diff(x)
    steps = np.sign(steps, out=steps).astype(np.int8) + 1  # one byte per step: fast, lean
    text = np.frombuffer(b"-0+", dtype=np.uint8)[steps].tobytes().decode("ascii")
    found = []
    for m in re.finditer(rf"\+{{{runs},}}-{{{runs},}}", text):
        start, end = m.start(), m.end()
        found.append(Peak(start + int(np.argmax(x[start:end + 1])), start, end))
    return found


def trapezoidal_integration(x: ArrayLike, f: ArrayLike) -> float:
    """``½ Σ (x_{i+1} − x_i)(f_i + f_{i+1})``: the trapezoid integral of f dx along the
    samples (open path: the last sample is not joined to the first)."""
    xa, fa = np.asarray(x, dtype=float), np.asarray(f, dtype=float)
    if xa.shape != fa.shape or xa.ndim != 1:
        raise ValueError(f"x and f must be 1-D of equal size, got {xa.shape} and {fa.shape}")
    return float(0.5 * np.sum(np.diff(xa) * (fa[1:] + fa[:-1])))


def filtfilt_zero_padded(b: ArrayLike, a: ArrayLike, x: ArrayLike) -> np.ndarray:
    """Forward-backward IIR filter as R signal's ``filtfilt``: zero initial state, the input
    padded at its end with ``2·max(len(a), len(b))`` zeros, no padding at its start.

    SciPy's ``filtfilt`` instead extends the input by odd reflection and starts from the
    steady state, so the two agree in the interior and differ near both ends.
    """
    from scipy import signal

    b, a, x = np.asarray(b, float), np.asarray(a, float), np.asarray(x, float)
    pad = 2 * max(a.size, b.size)
    y = signal.lfilter(b, a, np.concatenate([x, np.zeros(pad)]))
    return signal.lfilter(b, a, y[::-1])[::-1][:x.size]


@functools.lru_cache(maxsize=8)
def _butter(critical: float) -> tuple[np.ndarray, np.ndarray]:
    from scipy import signal

    if not 0.0 < critical < 1.0:
        raise ValueError(f"the critical frequency must lie in (0, 1) of Nyquist, got "
                         f"{critical}")
    return signal.butter(2, critical)


def cycle_samples(rec, start: int, stop: int, *, multiplier: float = -1.0,
                  vel_bf: float = VELOCITY_FILTER) -> dict[str, np.ndarray]:
    """workloopR's per-sample outputs of the cycle ``start:stop``: ``inst_velocity`` and
    ``filt_velocity`` (m/s), ``inst_power`` (W), ``percent_of_cycle`` (0…100); the first
    sample has no velocity (NaN), as in workloopR."""
    if stop - start < 3:
        raise ValueError(f"a cycle needs at least 3 samples, got {stop - start}")
    mx, nf = rec.si_factors()
    x, force = rec.length[start:stop] * mx, rec.force[start:stop] * nf
    velocity = np.full(x.size, np.nan)
    velocity[1:] = multiplier * np.diff(x) * rec.sample_rate
    filtered = np.full(x.size, np.nan)
    filtered[1:] = filtfilt_zero_padded(*_butter(vel_bf), velocity[1:])
    return {"inst_velocity": velocity, "filt_velocity": filtered,
            "inst_power": force * filtered,
            "percent_of_cycle": np.linspace(0.0, 100.0, x.size)}


def net_power_workloopr(rec, start: int, stop: int, **options) -> float:
    """workloopR's ``Net_Power`` of the cycle ``start:stop`` (W): the mean instantaneous
    power ``F · v̂`` with the velocity filtered within the cycle (see the module notes)."""
    return float(np.nanmean(cycle_samples(rec, start, stop, **options)["inst_power"]))


def net_powers_workloopr(rec, bounds: list[tuple[int, int]], *,
                         multiplier: float = -1.0, vel_bf: float = VELOCITY_FILTER
                         ) -> np.ndarray:
    """``net_power_workloopr`` of every cycle ``(start, stop)`` of ``bounds``: the cycles of
    one length are filtered together (one 2-D ``lfilter`` per length, so a recording of
    thousands of cycles costs a few NumPy calls, each linear in its samples)."""
    from scipy import signal

    b, a = _butter(vel_bf)
    pad = 2 * max(a.size, b.size)
    mx, nf = rec.si_factors()
    groups: dict[int, list[int]] = {}
    for i, (start, stop) in enumerate(bounds):
        groups.setdefault(stop - start, []).append(i)
    out = np.empty(len(bounds))
    blocks = [(n, members[k:k + 256]) for n, members in groups.items()
              for k in range(0, len(members), 256)]  # 256 cycles at a time: little memory
    for n, members in blocks:
        if n < 3:
            raise ValueError(f"a cycle needs at least 3 samples, got {n}")
        rows = np.array([bounds[i][0] for i in members])[:, None] + np.arange(n)
        velocity = multiplier * np.diff(rec.length[rows] * mx, axis=1) * rec.sample_rate
        y = signal.lfilter(b, a, np.pad(velocity, ((0, 0), (0, pad))), axis=1)
        y = signal.lfilter(b, a, y[:, ::-1], axis=1)[:, ::-1][:, :n - 1]
        out[members] = np.mean(rec.force[rows[:, 1:]] * nf * y, axis=1)
    return out


def phase_percent(rec, from_peak: bool = False) -> float | None:
    """workloopR's stimulus phase (percent of the cycle in [−50, 50)): from the first
    length maximum (``from_peak``) or from L0 a quarter cycle before it (default); None
    without a stimulus."""
    if not np.any(rec.stimulus > 0):
        return None
    frequency = rec.stimulus_train.get("cycle_frequency") or rec.frequency()
    phase = (int(np.argmax(rec.stimulus)) - int(np.argmax(rec.length))) / rec.sample_rate
    phase *= frequency
    if not from_peak:
        phase += 0.25
    return float(((phase + 0.5) % 1.0 - 0.5) * 100.0)


def invert_position(rec):
    """The recording with its length negated (workloopR's ``invert_position``), for rigs
    whose length transducer counts shortening as positive."""
    from dataclasses import replace

    return replace(rec, length=-rec.length)


def workloopr_peaks(rec) -> list[Peak]:
    """Length peaks ``(peak, start, end)`` found as workloopR finds them: the run rule of
    ``Recording.cycle_bounds`` (``find_peaks_runs``) on the length smoothed by R's
    zero-padded ``filtfilt``.
    Near the ends of a recording this smoothing pulls the length toward zero (docs)."""
    smooth = filtfilt_zero_padded(*_butter(0.05), rec.length)
    runs = int(np.floor(0.25 * rec.sample_rate / rec.frequency())) - 1
    return find_peaks_runs(smooth, max(runs, 1))
