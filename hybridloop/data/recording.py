"""Lab recordings of work-loop and isometric experiments: the ``Recording`` and its CSV reader.

A ``Recording`` holds time (s), length, force and a 0/1 stimulus channel as recorded, with
the units and the instrument's protocol. Its cycles, their work and power follow the
definitions of the R package workloopR (``data.cycles``; workloopR's own definitions in
``data.workloopr``); its stimulus pulses and trains are in ``data.stimulus``. What a
recording computes from its samples (its estimated frequency, its cycle bounds, its pulses
and trains) is computed once and kept on it (``memo``).

The gear ratio G of a lever arm divides length and multiplies force (work is unchanged).
Time follows workloopR: sample k (0-based) is at ``(k + 1)/fs``.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property, partial
from pathlib import Path
from typing import NamedTuple, TypeVar

import numpy as np

from ..core.errors import DataFileError
from .cycles import PEAK_DEFINITIONS, WHOLE_TOLERANCE, Cycle, CycleAnalysis
from .units import FORCE_UNITS, LENGTH_UNITS, TIME_UNITS
from .workloopr import Peak, find_peaks_runs

__all__ = ["CYCLE_DEFINITIONS", "Cycle", "CycleResult", "InstrumentStep", "Peak",
           "Recording", "SineFit", "fatigue_drift", "find_peaks_runs", "read_csv",
           "run_order", "warn_units"]

# Factors to SI (s, m, N) of the units a file may name: ``units`` (TIME_UNITS, ...); a
# .ddf naming another unit warns and is taken as mm / mN. The peak-based definitions (the
# "sine" cycles need no peaks): ``data.cycles``.
CYCLE_DEFINITIONS = PEAK_DEFINITIONS
CycleResult = Cycle  # the one analysed cycle; this name is kept for code that imports it
_T = TypeVar("_T")


class SineFit(NamedTuple):
    """``L ≈ offset + amplitude·sin(2πf t + psi)``: the length phase at t is ``2πf t + psi``."""

    offset: float
    amplitude: float
    psi: float


@dataclass(frozen=True)
class InstrumentStep:
    """One row of an instrument protocol: wait (s), then an action on a port with parameters."""

    wait: float
    action: str
    port: str
    params: tuple[float, ...]
    line: int = 0


@dataclass
class Recording:
    """A recorded experiment. ``kind`` is "workloop", "twitch", "tetanus" or "unknown".

    ``stimulus_train`` holds the train parameters of a work-loop protocol (offset s, pulse
    Hz, width ms, pulses, train Hz) when known; ``cycle_frequency`` (Hz) and ``amplitude``
    (zero-to-peak, length unit) describe the commanded sine.
    """

    time: np.ndarray
    length: np.ndarray
    force: np.ndarray
    stimulus: np.ndarray
    sample_rate: float
    units: dict[str, str] = field(default_factory=lambda: {"time": "s", "length": "mm",
                                                           "force": "mN"})
    kind: str = "unknown"
    cycle_frequency: float | None = None
    amplitude: float | None = None
    protocol: tuple[InstrumentStep, ...] = ()
    stimulus_train: dict[str, float] = field(default_factory=dict)
    file: str | None = None
    mtime: float | None = None
    gear_ratio: float = 1.0
    extra: dict[str, np.ndarray] = field(default_factory=dict)  # other CSV columns, by name

    def __post_init__(self) -> None:
        n = np.asarray(self.time).size
        for name in ("time", "length", "force", "stimulus"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != (n,):
                raise ValueError(f"{name} has shape {arr.shape}, expected ({n},)")
            setattr(self, name, arr)
        for name in ("length", "force"):
            _check_magnitude(name, getattr(self, name), self.file)

    def __len__(self) -> int:
        return self.time.size

    @property
    def name(self) -> str:
        return Path(self.file).name if self.file else "recording"

    def si_factors(self) -> tuple[float, float]:
        """(metres per length unit, newtons per force unit); unknown units count as mm, mN."""
        return (LENGTH_UNITS.get(self.units["length"], 1e-3),
                FORCE_UNITS.get(self.units["force"], 1e-3))

    def with_gear_ratio(self, ratio: float) -> Recording:
        """Correct for a lever of gear ratio ``ratio``: length / ratio, force × ratio."""
        if not ratio > 0:
            raise ValueError(f"the gear ratio must be > 0, got {ratio}")
        amp = None if self.amplitude is None else self.amplitude / ratio
        return replace(self, length=self.length / ratio, force=self.force * ratio,
                       amplitude=amp, gear_ratio=self.gear_ratio * ratio)

    @cached_property
    def _memo(self) -> dict:
        return {}

    def memo(self, key: Hashable, compute: Callable[[], _T]) -> _T:
        """``compute()`` once per ``key`` for this recording (results derived from its
        samples: the estimated frequency, cycle bounds, pulses, trains)."""
        if key not in self._memo:
            self._memo[key] = compute()
        return self._memo[key]

    # -- cycles -------------------------------------------------------------------------
    def frequency(self) -> float:
        """Cycle frequency (Hz): from the protocol, else the strongest length harmonic."""
        if self.cycle_frequency:
            return float(self.cycle_frequency)
        # the estimate costs an FFT and a 1-D minimisation: once per recording
        return self.memo(("frequency",), self._estimate_frequency)

    def _estimate_frequency(self) -> float:
        x = self.length - self.length.mean()
        spectrum = np.abs(np.fft.rfft(x))
        spectrum[0] = 0.0
        k = int(np.argmax(spectrum))
        if k == 0 or spectrum[k] == 0.0:
            raise DataFileError("the length does not oscillate: no cycle frequency",
                                file=self.file)
        # refine the spectral bin by least squares: the sine fit's residual is smallest at f
        from scipy.optimize import minimize_scalar

        step = self.sample_rate / x.size

        from .sinefit import sine_coefficients  # normal equations: no n × 3 lstsq

        # a long recording is fitted on every stride-th sample (at most ~200 000 samples,
        # at least 20 per cycle): the estimate rests on the duration, not the sample count
        stride = max(1, min(-(-x.size // 200_000), int(x.size / (20 * (k + 1)))))
        t, y = self.time[::stride], self.length[::stride]

        def residual(f: float) -> float:
            return sine_coefficients(t, y, 2 * np.pi * f)[3]

        best = minimize_scalar(residual, bounds=((k - 1) * step, (k + 1) * step),
                               method="bounded", options={"xatol": 1e-6 * step})
        return float(best.x)

    def cycle_bounds(self, definition: str = "lo") -> list[tuple[int, int]]:
        """Sample ranges ``(start, stop)`` (stop exclusive) of cycles 1, 2, ...
        (``data.cycles``), computed once per definition and cycle frequency."""
        from .cycles import cycle_bounds

        bounds = self.memo(("bounds", definition, self.frequency()),
                           lambda: cycle_bounds(self, definition))
        return list(bounds)

    def analyze(self, definition: str = "lo", keep: str | Sequence[int] | None = None,
                contiguous: bool = False, *, power: str = "work",
                tolerance: float = WHOLE_TOLERANCE) -> CycleAnalysis:
        """Work, net powers and stimulus phase of the kept cycles: ``keep`` as text
        (``"2:4"``, ``"1,3:5"``) or cycle numbers, None for every whole cycle
        (``data.cycles.analyze_cycles``, which this is)."""
        from .cycles import analyze_cycles

        return analyze_cycles(self, definition, keep, power=power, tolerance=tolerance,
                              contiguous=contiguous)

    # -- phase and stimulus -------------------------------------------------------------
    def sine_fit(self, start: int, stop: int) -> SineFit:
        """The least-squares sine at the cycle frequency on the samples ``start:stop``."""
        from .sinefit import sine_coefficients

        c, s, co, _ = sine_coefficients(self.time[start:stop], self.length[start:stop],
                                        2 * np.pi * self.frequency())
        return SineFit(c, float(np.hypot(s, co)), float(np.arctan2(co, s)))

    def stimulus_phase(self, start: int, stop: int) -> float | None:
        """Length phase (degrees in [0, 360)) of the first train that drives the cycle
        (``stimulus.trains_in``: a train just before the boundary drives the next one)."""
        from .stimulus import trains_in

        inside = trains_in(self, start, stop)
        if inside.size == 0:
            return None
        _, _, psi = self.sine_fit(start, stop)
        phase = 2 * np.pi * self.frequency() * inside[0] + psi
        return float(np.degrees(np.mod(phase, 2 * np.pi)))

    def isometric_timing(self) -> dict[str, float]:
        """Time (s) and force at the first stimulus sample and at the first force maximum:
        the short form of ``data.isometric.isometric_timing``, with its checks (a stimulus,
        a fixed length)."""
        from .isometric import isometric_timing

        t = isometric_timing(self, rise=(), relax=())
        return {"time_stim": t["stimulus_time"], "force_stim": t["stimulus_force"],
                "time_peak": t["peak_time"], "force_peak": t["peak_force"]}

    def column_sums(self) -> dict[str, float]:
        return {"time": float(self.time.sum()), "length": float(self.length.sum()),
                "force": float(self.force.sum()), "stimulus": float(self.stimulus.sum())}


MAX_SAMPLE = 1e100  # |length|, |force| in the recording's units: beyond, work overflows


def _check_magnitude(name: str, values: np.ndarray, file: str | None) -> None:
    """Refuse samples so large that work and power (sums of products) would overflow."""
    big = np.flatnonzero(~(np.abs(values) <= MAX_SAMPLE))
    if big.size:
        k = int(big[0])
        raise DataFileError(f"{name} sample {k + 1} is {values[k]:.6g}: beyond ±{MAX_SAMPLE:g} "
                            "the work and power of a cycle overflow (is the unit right?)",
                            file=file)


def fatigue_drift(mean_work: list[float], times: list[float]) -> dict:
    """Linear drift of work across a run whose first and last trials repeat one protocol.

    Returns the change ``last − first`` (J), the rate (J/s), the relative change and the
    time-corrected works ``W_i − rate·(t_i − t_first)`` (the correction of workloopR's
    ``time_correct``). Needs at least two trials.
    """
    if len(mean_work) < 2 or len(mean_work) != len(times):
        raise DataFileError("fatigue drift needs one time per trial and at least two trials")
    w, t = np.asarray(mean_work, float), np.asarray(times, float)
    span = t[-1] - t[0]
    if span <= 0:
        raise DataFileError("fatigue drift needs the last trial to come after the first")
    rate = (w[-1] - w[0]) / span
    return {"change": float(w[-1] - w[0]), "rate_per_s": float(rate),
            "relative_change": float((w[-1] - w[0]) / w[0]) if w[0] else float("nan"),
            "corrected": (w - rate * (t - t[0])).tolist()}


def run_order(recordings: list[Recording]) -> list[Recording]:
    """Recordings sorted by their recording time (``mtime``), stable for equal times."""
    return sorted(recordings, key=lambda r: (r.mtime is None, r.mtime or 0.0))


_ALIASES = {"time": "time", "t": "time", "length": "length", "position": "length",
            "force": "force", "stimulus": "stimulus", "stim": "stimulus"}


def read_csv(path: str | Path, *, time_unit: str = "s", length_unit: str = "mm",
             force_unit: str = "mN", cycle_frequency: float | None = None) -> Recording:
    """Read a CSV with a header row naming time, length, force and optionally stimulus
    (case-insensitive; workloopR's Time, Position, Force, Stim are accepted).

    Time is converted to s; length and force keep their units (recorded in ``units``).
    Raises ``DataFileError`` naming the file and line for a bad header or cell.
    """
    path = Path(path)
    for kind, unit, units in (("time", time_unit, TIME_UNITS),
                              ("length", length_unit, LENGTH_UNITS),
                              ("force", force_unit, FORCE_UNITS)):
        if unit not in units:
            raise DataFileError(f"{kind} unit must be one of {', '.join(units)}, "
                                f"got {unit!r}", file=str(path))
    from ..system.textio import MAX_CSV_LINE, check_text_file, finite_table
    from .csvread import read_header, read_rows  # fast C parser, line-numbered errors

    error = partial(DataFileError, file=str(path))
    # bytes checked, then released; lines below the csv module's field limit (131072)
    check_text_file(path, error, what="CSV recording", max_line=MAX_CSV_LINE)
    header = read_header(path)
    names = _column_names(path, [header])
    table = read_rows(path, header)
    if table.shape[0] < 2:
        raise DataFileError("fewer than two samples", file=str(path))
    finite_table(table, [h.strip() for h in header], 2, error)
    col = {n: table[:, j] for j, n in enumerate(names) if n}
    t = col["time"] if time_unit == "s" else col["time"] * TIME_UNITS[time_unit]
    if not np.all(np.diff(t) > 0):
        bad = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 3
        raise DataFileError("time must increase from row to row", file=str(path), line=bad)
    rate = float((t.size - 1) / (t[-1] - t[0]))
    stim = col.get("stimulus", np.zeros_like(t))
    extra = {h.strip(): table[:, j] for j, (h, n) in enumerate(zip(header, names,
                                                                     strict=True)) if not n}
    return Recording(t, col["length"], col["force"], stim, rate,
                     {"time": "s", "length": length_unit, "force": force_unit},
                     cycle_frequency=cycle_frequency, file=str(path),
                     mtime=path.stat().st_mtime, extra=extra)


def _column_names(path: Path, rows: list[list[str]]) -> list[str | None]:
    """The canonical name of each header cell (None: a column that is not read)."""
    if not rows:
        raise DataFileError("empty file: expected a header row time,length,force[,stimulus]",
                            file=str(path), line=1)
    names = [_ALIASES.get(h.strip().lower()) for h in rows[0]]
    missing = [c for c in ("time", "length", "force") if c not in names]
    if missing:
        raise DataFileError(f"header lacks column(s) {', '.join(missing)} (found "
                            f"{', '.join(h.strip() for h in rows[0])}); expected "
                            "time,length,force[,stimulus]", file=str(path), line=1)
    return names


def warn_units(file: str, line: int | None, length_unit: str, force_unit: str) -> None:
    odd = []
    if length_unit != "mm":
        odd.append(f"length in {length_unit!r}")
    if force_unit != "mN":
        odd.append(f"force in {force_unit!r}")
    unknown = [u for u, table in ((length_unit, LENGTH_UNITS), (force_unit, FORCE_UNITS))
               if u not in table]
    if unknown:  # a unit of the table (data.units) is converted exactly and says nothing
        how = (f"unknown unit(s) {', '.join(map(repr, unknown))} are taken as mm and mN for "
               "work and power")
        where = f"{file}:{line}" if line else file
        warnings.warn(f"{where}: non-standard units ({', '.join(odd)}; expected mm and mN): "
                      f"{how}", UserWarning, stacklevel=3)
