"""The cycles of a recording: where they start and stop, which are whole, which are kept,
their work and power, and phase averages over them.

**Cycle bounds** (``cycle_bounds``; ``Recording.cycle_bounds`` computes them once per
recording). Peak-based cycles follow workloopR, so its published numbers are reproduced to
the printed digits:

* the length is smoothed by a 2nd-order Butterworth low pass (critical frequency 0.05 of
  Nyquist, forward-backward) and its peaks found by workloopR's run rule
  (``workloopr.find_peaks_runs``);
* ``"p2p"`` cycles run from one length peak to the next, ``"lo"`` cycles from rest length
  L0 on the rising edge (the index midway between a trough and the following peak) to the
  next; the first and last partial pieces belong to no cycle; cycles are numbered from 1;
  ``"t2t"`` cycles run from trough to trough (the start of each peak's rise, then the end
  of the last peak's fall);
* ``"sine"``: the length of the whole record is fitted by least squares with
  ``L ≈ c + A sin(2πf t + ψ)``; cycle boundaries are the times where ``2πf t + ψ`` is a
  multiple of 2π (rest length, lengthening), each on the nearest sample. A boundary must
  lie within the record (half a sample of tolerance at either end), so a record of k
  periods gives k − 1 whole cycles, or k when it starts and ends at phase 0. Needs no peak
  detection, so short records (a few periods) split as well as long ones.

A cycle ``(start, stop)`` holds the samples after one split up to and including the next.

**Whole cycles.** workloopR counts the pieces at the ends of the motion even when they are
not whole (the last p2p "cycle" of ``workloop.ddf`` is the length's return to rest: 281
samples against 357). hybridloop keeps that numbering, but a cycle enters a result only if
it is whole, ``|n_samples − f_s/f| ≤ tolerance · f_s/f`` (tolerance 0.1 by default), unless
the kept cycles name it: an explicit selection is obeyed as given, so workloopR's numbers
(e.g. its vignette's ``keep_cycles = 3:5``) stay reproduced. The tolerance separates the
two cases found in practice: whole cycles differ from the period by a sample or two
(0.3 %), broken ones by about a quarter cycle (21-25 %).

**Kept cycles** are written one way everywhere (the scenario keys ``data.keep`` and
``analysis.keep``, the option ``--keep``): 1-based numbers and inclusive ranges separated
by commas, ``2:4``, ``2,4``, ``1,3:5``; empty keeps every whole cycle (``parse_keep``).

**Work and power.** The work of a cycle is ``W = −Σ ½(F_i + F_{i+1})(x_{i+1} − x_i)`` over
its samples (open path, trapezoid: ``workloopr.trapezoidal_integration``; x in m and F in
N, so W in J; positive when the muscle does work). Its net power is either work ÷ duration
``n_samples / fs`` ("work", hybridloop's default: ``W·f`` for whole cycles) or workloopR's
mean of F·v̂ ("workloopR", ``data.workloopr``). Both are computed in one pass over each
cycle's samples, so the cost is linear in the recording's length. (``core.work.net_work``
is another concept: the work of a closed loop, the path joined back to its start.)

The functions take any object with the ``Recording`` attributes they read, so this module
does not import ``recording`` (which builds on it).
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import DataFileError, HybridloopError, ScenarioError
from ..core.phase import TWO_PI, phase_grid
from .workloopr import (
    POWER_DEFINITIONS,
    cycle_samples,
    find_peaks_runs,
    net_powers_workloopr,
    trapezoidal_integration,
)

CYCLE_DEFINITIONS = ("lo", "p2p", "t2t", "sine")
PEAK_DEFINITIONS = ("lo", "p2p", "t2t")
WHOLE_TOLERANCE = 0.1
_ITEM = re.compile(r"^\s*(\d+)\s*(?::\s*(\d+)\s*)?$")
KEEP_GRAMMAR = "cycle numbers and ranges such as 2:4, 2,4 or 1,3:5 (1-based, inclusive)"


def parse_keep(text: str, key: str = "data.keep") -> tuple[int, ...] | None:
    """The kept cycles written in ``text``: ``"2:4"`` → (2, 3, 4); ``"2,4"`` → (2, 4);
    ``"1,3:5"`` → (1, 3, 4, 5); ``""`` → None (every whole cycle).

    ``key`` names where the text came from: a scenario key (``data.keep``: a
    ``ScenarioError`` naming it) or a command-line option (``--keep``).
    """
    if not text.strip():
        return None
    out: list[int] = []
    for item in text.split(","):
        match = _ITEM.match(item)
        if not match:
            _refuse(key, f"expected {KEEP_GRAMMAR}, got {text!r}")
        lo = int(match.group(1))
        hi = int(match.group(2)) if match.group(2) else lo
        if lo < 1 or hi < lo:
            whole = "" if item.strip() == text.strip() else f" of {text!r}"
            _refuse(key, f"expected 1 <= first <= last, got {item.strip()!r}{whole}")
        out.extend(k for k in range(lo, hi + 1) if k not in out)
    return tuple(out)


def _refuse(key: str, message: str) -> None:
    if key.startswith("-"):
        raise HybridloopError(f"{key}: {message}")
    raise ScenarioError(message, key=key)


def as_keep(keep: str | Sequence[int] | None, key: str = "keep") -> tuple[int, ...] | None:
    """Kept cycles given as text (``parse_keep``), as cycle numbers, or None (every whole)."""
    if keep is None:
        return None
    if isinstance(keep, str):
        return parse_keep(keep, key)
    return tuple(int(k) for k in keep)


# -- bounds --------------------------------------------------------------------------------
def cycle_bounds(rec, definition: str = "lo") -> list[tuple[int, int]]:
    """Sample ranges ``(start, stop)`` (stop exclusive) of cycles 1, 2, ... of ``rec``
    (the module notes); ``Recording.cycle_bounds`` keeps them once computed."""
    if definition == "sine":
        return sine_cycle_bounds(rec)
    if definition not in PEAK_DEFINITIONS:
        raise ValueError(f"cycle definition must be one of {', '.join(CYCLE_DEFINITIONS)}, "
                         f"got {definition!r}")
    from scipy import signal

    if rec.time.size < 16:
        raise DataFileError(f"{rec.time.size} samples are too few to split into cycles",
                            file=rec.file)
    b, a = signal.butter(2, 0.05)
    smooth = signal.filtfilt(b, a, rec.length)
    runs = int(np.floor(0.25 * rec.sample_rate / rec.frequency())) - 1
    peaks = find_peaks_runs(smooth, max(runs, 1))
    if len(peaks) < 2:
        raise DataFileError(f"fewer than two length peaks: no complete {definition} cycle",
                            file=rec.file)
    if definition == "p2p":
        splits = [p.peak for p in peaks]
    elif definition == "t2t":  # troughs: each rise's start, then the last fall's end
        splits = [p.start for p in peaks] + [peaks[-1].end]
    else:  # rest length on the rising edge, midway trough → peak; the rounding (half to
        # even) is done on 1-based indices, as workloopR does, so ties fall the same way
        splits = [int(round((p.start + p.peak + 2) / 2)) - 1 for p in peaks]
        splits[0], splits[-1] = peaks[0].start, peaks[-1].peak
    return [(lo + 1, hi + 1) for lo, hi in zip(splits[:-1], splits[1:], strict=False)]


def sine_cycle_bounds(rec) -> list[tuple[int, int]]:
    """``(start, stop)`` of the whole cycles between phase-0 crossings of the sine fitted to
    the whole record."""
    n = len(rec)
    if n < 8:
        raise DataFileError(f"{n} samples are too few to split into cycles", file=rec.file)
    omega = TWO_PI * rec.frequency()
    fit = rec.sine_fit(0, n)
    if not fit.amplitude > 0:
        raise DataFileError("the length does not oscillate: no sine cycles", file=rec.file)
    return phase_zero_bounds(rec, omega, fit.psi)


def phase_zero_bounds(rec, omega: float, psi: float) -> list[tuple[int, int]]:
    """Whole cycles between the times where ``omega·t + psi`` is a multiple of 2π."""
    half = 0.5 / rec.sample_rate
    first = int(np.ceil((omega * (rec.time[0] - half) + psi) / TWO_PI))
    last = int(np.floor((omega * (rec.time[-1] + half) + psi) / TWO_PI))
    crossings = (TWO_PI * np.arange(first, last + 1) - psi) / omega
    splits = [_nearest(rec.time, t) for t in crossings]
    bounds = [(a + 1, b + 1) for a, b in zip(splits[:-1], splits[1:], strict=False) if b > a]
    if not bounds:
        periods = (rec.time[-1] - rec.time[0]) * omega / TWO_PI
        raise DataFileError(f"no whole cycle in {periods:.2f} periods", file=rec.file)
    return bounds


def _nearest(time: np.ndarray, t: float) -> int:
    k = int(np.clip(np.searchsorted(time, t), 1, time.size - 1))
    return k if abs(time[k] - t) < abs(time[k - 1] - t) else k - 1


# -- selection -----------------------------------------------------------------------------
def is_whole(start: int, stop: int, period: float, tolerance: float = WHOLE_TOLERANCE
             ) -> bool:
    """Whether ``stop − start`` samples are within ``tolerance`` of a period (samples)."""
    return abs((stop - start) - period) <= tolerance * period


@dataclass(frozen=True)
class Selection:
    """The cycles of one definition that enter a result: ``kept`` and ``excluded`` cycle
    numbers (1-based), the bounds of every cycle, the period in samples, the tolerance."""

    definition: str
    bounds: list[tuple[int, int]]
    kept: tuple[int, ...]
    excluded: tuple[int, ...]
    period_samples: float
    tolerance: float

    @property
    def kept_bounds(self) -> list[tuple[int, int]]:
        return [self.bounds[k - 1] for k in self.kept]

    @property
    def span(self) -> tuple[int, int]:
        """First sample of the first kept cycle, stop of the last."""
        return self.bounds[self.kept[0] - 1][0], self.bounds[self.kept[-1] - 1][1]


def select_cycles(rec, definition: str = "lo", keep: str | Sequence[int] | None = None,
                  tolerance: float = WHOLE_TOLERANCE, key: str = "keep") -> Selection:
    """The kept cycles of ``rec``: those ``keep`` names (text or numbers, obeyed as given),
    or every whole cycle; refuses numbers beyond the recording and an empty result."""
    if not tolerance >= 0:
        raise HybridloopError(f"the whole-cycle tolerance must be >= 0, got {tolerance}")
    wanted = as_keep(keep, key)
    bounds = rec.cycle_bounds(definition)
    period = rec.sample_rate / rec.frequency()
    if wanted is not None:
        missing = [k for k in wanted if not 1 <= k <= len(bounds)]
        if missing:
            raise DataFileError(f"cycle(s) {', '.join(map(str, missing))} requested but "
                                f"the recording has {len(bounds)} complete {definition} "
                                "cycles", file=rec.file)
        return Selection(definition, bounds, wanted, (), period, tolerance)
    whole = [is_whole(s, e, period, tolerance) for s, e in bounds]
    kept = tuple(k for k, w in enumerate(whole, start=1) if w)
    if not kept:
        raise DataFileError(f"no whole {definition} cycle (a whole cycle has {period:.0f} "
                            f"± {tolerance * period:.0f} samples); name cycles in the kept "
                            "cycles (--keep, data.keep) to use them anyway", file=rec.file)
    excluded = tuple(k for k, w in enumerate(whole, start=1) if not w)
    return Selection(definition, bounds, kept, excluded, period, tolerance)


# -- analysis ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Cycle:
    """One analysed cycle: 1-based ``index``, samples ``start:stop``, work (J), both net
    powers (W), stimulus phase (degrees, 0° = rest length while lengthening, from the
    cycle's sine fit; None without a stimulus) and whether it is whole."""

    index: int
    start: int
    stop: int
    work: float
    net_power_work: float
    net_power_workloopR: float
    stimulus_phase_deg: float | None
    whole: bool

    def net_power(self, definition: str = "work") -> float:
        """Net power (W) by ``definition``: "work" (work ÷ duration) or "workloopR"."""
        return self.net_power_work if definition == "work" else self.net_power_workloopR

    def to_dict(self, power: str = "work") -> dict:
        return {"index": self.index, "start": self.start, "stop": self.stop,
                "samples": self.stop - self.start, "whole": self.whole, "work": self.work,
                "net_power": self.net_power(power), "net_power_work": self.net_power_work,
                "net_power_workloopR": self.net_power_workloopR,
                "stimulus_phase_deg": self.stimulus_phase_deg}


@dataclass
class CycleAnalysis:
    """The cycles of one recording that enter its result, and those left out. Iterating
    over it (or indexing it) gives the cycles that enter the result."""

    definition: str
    power: str
    tolerance: float
    period_samples: float
    cycles: list[Cycle]
    excluded: list[Cycle] = field(default_factory=list)

    def __iter__(self) -> Iterator[Cycle]:
        return iter(self.cycles)

    def __len__(self) -> int:
        return len(self.cycles)

    def __getitem__(self, i: int) -> Cycle:
        return self.cycles[i]

    @property
    def mean_work(self) -> float:
        return float(np.mean([c.work for c in self.cycles]))

    @property
    def mean_net_power(self) -> float:
        return float(np.mean([c.net_power(self.power) for c in self.cycles]))

    def to_dict(self) -> dict:
        return {"cycles": [c.to_dict(self.power) for c in self.cycles],
                "excluded_cycles": [c.to_dict(self.power) for c in self.excluded],
                "mean_work": self.mean_work, "mean_net_power": self.mean_net_power,
                "power_definition": self.power, "whole_tolerance": self.tolerance,
                "period_samples": self.period_samples}

    def notes(self, name: str) -> list[str]:
        """One line per excluded cycle, for standard error."""
        span = self.tolerance * self.period_samples
        return [f"{name}: {self.definition} cycle {c.index} is not whole ({c.stop - c.start} "
                f"samples, a whole cycle has {self.period_samples:.0f} ± {span:.0f}): left "
                "out of the mean; name it in --keep to include it" for c in self.excluded]


def analyze_cycles(rec, definition: str = "lo", keep: str | Sequence[int] | None = None,
                   *, power: str = "work", tolerance: float = WHOLE_TOLERANCE,
                   contiguous: bool = False) -> CycleAnalysis:
    """Work, net powers and stimulus phase of the kept cycles (``select_cycles``).

    By default a cycle's path starts one sample after the split (workloopR), so the step
    across the split is in no cycle: for "lo" cycles it lies where the length changes
    fastest and biases the work by about −F·ΔL·2π/(samples per cycle).
    ``contiguous=True`` includes that step, so consecutive cycles tile the trace.
    """
    if power not in POWER_DEFINITIONS:
        raise HybridloopError(f"--power must be one of {', '.join(POWER_DEFINITIONS)}, "
                              f"got {power!r}")
    sel = select_cycles(rec, definition, keep, tolerance)
    numbers = sel.kept + sel.excluded
    powers = net_powers_workloopr(rec, [sel.bounds[k - 1] for k in numbers])
    rows = {k: _cycle(rec, k, *sel.bounds[k - 1], p, sel.period_samples, tolerance,
                      contiguous) for k, p in zip(numbers, powers, strict=True)}
    bad = [c.index for c in rows.values()
           if not np.isfinite([c.work, c.net_power_work, c.net_power_workloopR]).all()]
    if bad:
        raise DataFileError(f"the work or net power of {definition} cycle {bad[0]} is not "
                            "finite (the samples overflow the sums)", file=rec.file)
    return CycleAnalysis(definition, power, tolerance, sel.period_samples,
                         [rows[k] for k in sel.kept], [rows[k] for k in sorted(sel.excluded)])


def cycle_work(rec, first: int, stop: int) -> float:
    """Open-path work (J) of the samples ``first:stop`` (the module notes)."""
    mx, nf = rec.si_factors()
    return -trapezoidal_integration(rec.length[first:stop] * mx, rec.force[first:stop] * nf)


def _cycle(rec, index: int, start: int, stop: int, power_workloopr: float, period: float,
           tolerance: float, contiguous: bool) -> Cycle:
    work = cycle_work(rec, start - 1 if contiguous else start, stop)
    return Cycle(index, start, stop, work, work * rec.sample_rate / (stop - start),
                 float(power_workloopr), rec.stimulus_phase(start, stop),
                 is_whole(start, stop, period, tolerance))


# -- phase averages ------------------------------------------------------------------------
def phase_rows(rec, bounds: list[tuple[int, int]], omega: float, psi: float,
               values: np.ndarray, n_phase: int) -> np.ndarray:
    """``values`` of each cycle of ``bounds`` at phases ``2πk/n`` (cycles × phases; phase
    of sample i: ``omega·t_i + psi``; periodic linear interpolation within each cycle)."""
    grid = phase_grid(n_phase)
    rows = []
    for s, e in bounds:
        ph = np.mod(omega * rec.time[s:e] + psi, TWO_PI)
        order = np.argsort(ph)
        rows.append(np.interp(grid, ph[order], values[s:e][order], period=TWO_PI))
    return np.array(rows)


def phase_average(rec, bounds: list[tuple[int, int]], omega: float, psi: float,
                  values: np.ndarray, n_phase: int) -> np.ndarray:
    """Mean over the cycles ``bounds`` of ``values`` at phases ``2πk/n`` (``phase_rows``)."""
    return np.mean(phase_rows(rec, bounds, omega, psi, values, n_phase), axis=0)


# -- per-sample tables ---------------------------------------------------------------------
SAMPLE_COLUMNS = ("cycle", "time", "length", "force", "stimulus", "inst_velocity",
                  "filt_velocity", "inst_power", "percent_of_cycle")


def cycle_sample_table(rec, analysis: CycleAnalysis) -> np.ndarray:
    """workloopR's per-sample cycle table (rows: samples of the analysed cycles; columns:
    ``SAMPLE_COLUMNS``; velocity in m/s, power in W, length and force as recorded)."""
    blocks = []
    for c in analysis.cycles:
        extra = cycle_samples(rec, c.start, c.stop)
        s = slice(c.start, c.stop)
        blocks.append(np.column_stack([np.full(c.stop - c.start, c.index), rec.time[s],
                                       rec.length[s], rec.force[s], rec.stimulus[s]]
                                      + [extra[k] for k in SAMPLE_COLUMNS[5:]]))
    return np.vstack(blocks)


def write_cycle_samples(path, rec, analysis: CycleAnalysis) -> None:
    table = cycle_sample_table(rec, analysis)
    np.savetxt(path, table, delimiter=",", header=",".join(SAMPLE_COLUMNS), comments="",
               fmt=["%d"] + ["%.10g"] * (len(SAMPLE_COLUMNS) - 1))


def parse_cycles(text: str, option: str = "--keep") -> tuple[int, ...] | None:
    """``parse_keep`` under its former name, for code that imports it."""
    return parse_keep(text, option)


def whole_range(rec, bounds: list[tuple[int, int]], definition: str,
                tolerance: float = WHOLE_TOLERANCE) -> tuple[int, int]:
    """First and last whole cycle (``select_cycles`` without a selection)."""
    sel = select_cycles(rec, definition, None, tolerance)
    return sel.kept[0], sel.kept[-1]
