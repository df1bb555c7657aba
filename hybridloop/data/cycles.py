"""The cycles of a recording that a result is made of: whole cycles, kept cycles, power.

``Recording.cycle_bounds`` numbers cycles as workloopR does, and like workloopR it counts
the pieces at the ends of the motion even when they are not whole (the last p2p "cycle" of
``workloop.ddf`` is the length's return to rest: 281 samples against 357). hybridloop
keeps that numbering, but a cycle enters a result only if it is **whole**:

    | n_samples − f_s / f | ≤ tolerance · f_s / f      (tolerance 0.1 by default),

``f`` the cycle frequency (protocol, else the length's spectrum). Cycles that are not whole
are excluded and reported, unless ``keep`` names them: an explicit selection is obeyed as
given, so workloopR's numbers (e.g. its vignette's ``keep_cycles = 3:5``) stay reproduced.
The tolerance separates the two cases found in practice: whole cycles differ from the
period by a sample or two (0.3 %), broken ones by about a quarter cycle (21-25 %).

The work of a cycle and its two net powers ("work": work ÷ duration, hybridloop's
default; "workloopR": the mean of F·v̂, ``data.workloopr``) are computed here in one pass over
each cycle's samples, so the cost is linear in the recording's length.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import DataFileError, HybridloopError
from .recording import Recording
from .workloopr import POWER_DEFINITIONS, cycle_samples, net_powers_workloopr

WHOLE_TOLERANCE = 0.1
_ITEM = re.compile(r"^\s*(\d+)\s*(?::\s*(\d+)\s*)?$")


def parse_cycles(text: str, option: str = "--keep") -> tuple[int, ...] | None:
    """``"2:4"`` → (2, 3, 4); ``"2,4"`` → (2, 4); ``"1,3:5"`` → (1, 3, 4, 5); ``""`` →
    None (every whole cycle). Numbers are 1-based; ranges are inclusive."""
    if not text.strip():
        return None
    out: list[int] = []
    for item in text.split(","):
        match = _ITEM.match(item)
        if not match:
            raise HybridloopError(f"{option}: expected cycle numbers and ranges such as "
                                  f"2:4 or 2,4, got {text!r}")
        lo = int(match.group(1))
        hi = int(match.group(2)) if match.group(2) else lo
        if lo < 1 or hi < lo:
            raise HybridloopError(f"{option}: expected 1 <= first <= last in {item.strip()!r}")
        out.extend(k for k in range(lo, hi + 1) if k not in out)
    return tuple(out)


@dataclass(frozen=True)
class Cycle:
    """One analysed cycle: 1-based ``index``, samples ``start:stop``, work (J), both net
    powers (W), stimulus phase (degrees, hybridloop's sine fit) and whether it is whole."""

    index: int
    start: int
    stop: int
    work: float
    net_power_work: float
    net_power_workloopR: float
    stimulus_phase_deg: float | None
    whole: bool

    def net_power(self, definition: str) -> float:
        return self.net_power_work if definition == "work" else self.net_power_workloopR

    def to_dict(self, power: str) -> dict:
        return {"index": self.index, "start": self.start, "stop": self.stop,
                "samples": self.stop - self.start, "whole": self.whole, "work": self.work,
                "net_power": self.net_power(power), "net_power_work": self.net_power_work,
                "net_power_workloopR": self.net_power_workloopR,
                "stimulus_phase_deg": self.stimulus_phase_deg}


@dataclass
class CycleAnalysis:
    """The cycles of one recording that enter its result, and those left out."""

    definition: str
    power: str
    tolerance: float
    period_samples: float
    cycles: list[Cycle]
    excluded: list[Cycle] = field(default_factory=list)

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


def analyze_cycles(rec: Recording, definition: str = "lo",
                   keep: Sequence[int] | None = None, *, power: str = "work",
                   tolerance: float = WHOLE_TOLERANCE, contiguous: bool = False
                   ) -> CycleAnalysis:
    """Work, net power and stimulus phase of the cycles ``keep`` (1-based; None: every
    whole cycle). ``contiguous`` includes the sample step across each split (see
    ``Recording.analyze``)."""
    if power not in POWER_DEFINITIONS:
        raise HybridloopError(f"--power must be one of {', '.join(POWER_DEFINITIONS)}, "
                              f"got {power!r}")
    if not tolerance >= 0:
        raise HybridloopError(f"the whole-cycle tolerance must be >= 0, got {tolerance}")
    bounds = rec.cycle_bounds(definition)
    wanted = range(1, len(bounds) + 1) if keep is None else keep
    missing = [k for k in wanted if not 1 <= k <= len(bounds)]
    if missing:
        raise DataFileError(f"cycle(s) {', '.join(map(str, missing))} requested but the "
                            f"recording has {len(bounds)} {definition} cycles",
                            file=rec.file)
    period = rec.sample_rate / rec.frequency()
    powers = net_powers_workloopr(rec, [bounds[k - 1] for k in wanted])
    rows = [_cycle(rec, k, *bounds[k - 1], p, period, tolerance, contiguous)
            for k, p in zip(wanted, powers, strict=True)]
    used = [c for c in rows if c.whole or keep is not None]
    if not used:
        raise DataFileError(f"no whole {definition} cycle (a whole cycle has {period:.0f} "
                            f"± {tolerance * period:.0f} samples); name cycles in --keep "
                            "to analyse them anyway", file=rec.file)
    excluded = [c for c in rows if not (c.whole or keep is not None)]
    return CycleAnalysis(definition, power, tolerance, period, used, excluded)


def _cycle(rec: Recording, index: int, start: int, stop: int, power_workloopr: float,
           period: float, tolerance: float, contiguous: bool) -> Cycle:
    mx, nf = rec.si_factors()
    first = start - 1 if contiguous else start
    x, force = rec.length[first:stop] * mx, rec.force[first:stop] * nf
    work = float(-0.5 * np.sum(np.diff(x) * (force[1:] + force[:-1])))
    return Cycle(index, start, stop, work, work * rec.sample_rate / (stop - start),
                 float(power_workloopr), rec.stimulus_phase(start, stop),
                 abs((stop - start) - period) <= tolerance * period)


SAMPLE_COLUMNS = ("cycle", "time", "length", "force", "stimulus", "inst_velocity",
                  "filt_velocity", "inst_power", "percent_of_cycle")


def cycle_sample_table(rec: Recording, analysis: CycleAnalysis) -> np.ndarray:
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


def write_cycle_samples(path, rec: Recording, analysis: CycleAnalysis) -> None:
    table = cycle_sample_table(rec, analysis)
    np.savetxt(path, table, delimiter=",", header=",".join(SAMPLE_COLUMNS), comments="",
               fmt=["%d"] + ["%.10g"] * (len(SAMPLE_COLUMNS) - 1))


def whole_range(rec: Recording, bounds: list[tuple[int, int]], definition: str,
                tolerance: float = WHOLE_TOLERANCE) -> tuple[int, int]:
    """First and last whole cycle of ``bounds`` (the rule of ``analyze_cycles``): without a
    selection, a recording's partial first or last cycle enters no loop or activation."""
    period = rec.sample_rate / rec.frequency()
    whole = [k for k, (s, e) in enumerate(bounds, start=1)
             if abs((e - s) - period) <= tolerance * period]
    if not whole:
        raise DataFileError(f"no whole {definition} cycle (a whole cycle has {period:.0f} "
                            f"± {tolerance * period:.0f} samples); name cycles in the "
                            "selection to use them anyway", file=rec.file)
    return whole[0], whole[-1]
