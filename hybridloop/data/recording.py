"""Lab recordings of work-loop and isometric experiments: cycles, work, power, stimulus phase.

A ``Recording`` holds time (s), length, force and a 0/1 stimulus channel as recorded, with
the units and the instrument's protocol. Cycle splitting, work and power follow the
definitions of the R package workloopR (so its published reference numbers are
reproduced to the printed digits):

* cycles are found on the length smoothed by a 2nd-order Butterworth low pass (critical
  frequency 0.05 of Nyquist, forward-backward); a peak is a run of at least
  ``floor(fs/(4 f)) − 1`` rising samples followed by as many falling ones;
* ``"p2p"`` cycles run from one length peak to the next, ``"lo"`` cycles from rest length
  L0 on the rising edge (the index midway between a trough and the following peak) to the
  next; the first and last partial pieces belong to no cycle; cycles are numbered from 1;
  ``"t2t"`` cycles run from trough to trough (the start of each peak's rise, then the end
  of the last peak's fall); which cycles are whole: ``hybridloop.data.cycles``;
* the work of a cycle is ``W = −Σ ½(F_i + F_{i+1})(x_{i+1} − x_i)`` over its samples
  (open path, trapezoid; x in m and F in N, so W in J; positive when the muscle does work);
* the net power of a cycle is its work divided by its duration ``n_samples / fs`` (W): the
  mean power delivered over the samples assigned to that cycle, ``W·f`` for whole cycles;
* the gear ratio G of a lever arm divides length and multiplies force (work is unchanged).

Time follows workloopR: sample k (0-based) is at ``(k + 1)/fs``.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path

import numpy as np

from ..core.errors import DataFileError
from .units import FORCE_UNITS, LENGTH_UNITS, TIME_UNITS

# Factors to SI (s, m, N) of the units a file may name: ``units`` (TIME_UNITS, ...); a
# .ddf naming another unit warns and is taken as mm / mN. "sine" cycles: ``cycles_sine``.
CYCLE_DEFINITIONS = ("lo", "p2p", "t2t")


@dataclass(frozen=True)
class InstrumentStep:
    """One row of an instrument protocol: wait (s), then an action on a port with parameters."""

    wait: float
    action: str
    port: str
    params: tuple[float, ...]
    line: int = 0


@dataclass(frozen=True)
class CycleResult:
    """One cycle: 1-based ``index``, samples ``start:stop``, work (J), net power (W), and the
    phase (degrees, 0° = rest length while lengthening) of its first stimulus, or None."""

    index: int
    start: int
    stop: int
    work: float
    net_power: float
    stimulus_phase_deg: float | None

    def to_dict(self) -> dict:
        return {"index": self.index, "work": self.work, "net_power": self.net_power,
                "stimulus_phase_deg": self.stimulus_phase_deg}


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

    # -- cycles -------------------------------------------------------------------------
    def frequency(self) -> float:
        """Cycle frequency (Hz): from the protocol, else the strongest length harmonic."""
        if self.cycle_frequency:
            return float(self.cycle_frequency)
        cached = self.__dict__.get("_estimated_frequency")
        if cached is None:  # the estimate costs an FFT and a 1-D minimisation: do it once
            cached = self.__dict__["_estimated_frequency"] = self._estimate_frequency()
        return cached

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
        """Sample ranges ``(start, stop)`` (stop exclusive) of complete cycles 1, 2, ..."""
        if definition == "sine":  # phase 0 of the fitted sine, whole cycles (_cycles_sine)
            from .cycles_sine import sine_cycle_bounds

            return sine_cycle_bounds(self)
        if definition not in CYCLE_DEFINITIONS:
            raise ValueError(f"cycle definition must be 'lo', 'p2p' or 't2t', got "
                             f"{definition!r}")
        from scipy import signal

        if self.time.size < 16:
            raise DataFileError(f"{self.time.size} samples are too few to split into cycles",
                                file=self.file)
        b, a = signal.butter(2, 0.05)
        smooth = signal.filtfilt(b, a, self.length)
        runs = int(np.floor(0.25 * self.sample_rate / self.frequency())) - 1
        peaks = find_peaks_runs(smooth, max(runs, 1))
        if len(peaks) < 2:
            raise DataFileError(f"fewer than two length peaks: no complete {definition} cycle",
                                file=self.file)
        if definition == "p2p":
            splits = [p for p, _, _ in peaks]
        elif definition == "t2t":  # troughs: each rise's start, then the last fall's end
            splits = [s for _, s, _ in peaks] + [peaks[-1][2]]
        else:  # rest length on the rising edge, midway trough → peak; the rounding (half to
            # even) is done on 1-based indices, as workloopR does, so ties fall the same way
            splits = [int(round((s + p + 2) / 2)) - 1 for p, s, _ in peaks]
            splits[0], splits[-1] = peaks[0][1], peaks[-1][0]
        # A cycle holds the samples after one split up to and including the next.
        return [(lo + 1, hi + 1) for lo, hi in zip(splits[:-1], splits[1:], strict=False)]

    def analyze(self, definition: str = "lo", keep: tuple[int, int] | None = None,
                contiguous: bool = False) -> list[CycleResult]:
        """Work, net power and stimulus phase of cycles ``keep = (first, last)`` (1-based,
        inclusive; all cycles if None).

        By default a cycle's path starts one sample after the split (workloopR), so the step
        across the split is in no cycle: for "lo" cycles it lies where the length changes
        fastest and biases the work by about −F·ΔL·2π/(samples per cycle).
        ``contiguous=True`` includes that step, so consecutive cycles tile the trace.
        """
        bounds = self.cycle_bounds(definition)
        lo, hi = keep if keep else (1, len(bounds))
        if lo < 1 or hi > len(bounds) or lo > hi:
            raise DataFileError(f"cycles {lo}:{hi} requested but the recording has "
                                f"{len(bounds)} complete {definition} cycles", file=self.file)
        mx, nf = self.si_factors()
        out = []
        for index in range(lo, hi + 1):
            start, stop = bounds[index - 1]
            first = start - 1 if contiguous else start
            x, F = self.length[first:stop] * mx, self.force[first:stop] * nf
            work = float(-0.5 * np.sum(np.diff(x) * (F[1:] + F[:-1])))
            out.append(CycleResult(index, start, stop, work,
                                   work * self.sample_rate / (stop - start),
                                   self.stimulus_phase(start, stop)))
        return out

    # -- phase and stimulus -------------------------------------------------------------
    def sine_fit(self, start: int, stop: int) -> tuple[float, float, float]:
        """``(offset, amplitude, psi)`` of ``L ≈ offset + amplitude·sin(2πf t + psi)`` on the
        samples ``start:stop``, so the length phase at time t is ``2πf t + psi``."""
        from .sinefit import sine_coefficients

        c, s, co, _ = sine_coefficients(self.time[start:stop], self.length[start:stop],
                                        2 * np.pi * self.frequency())
        return c, float(np.hypot(s, co)), float(np.arctan2(co, s))

    def stimulus_phase(self, start: int, stop: int) -> float | None:
        """Length phase (degrees in [0, 360)) of the first train that drives the cycle
        (``cycles_sine.trains_in``: a train just before the boundary drives the next one)."""
        from .cycles_sine import trains_in

        inside = trains_in(self, start, stop)
        if inside.size == 0:
            return None
        _, _, psi = self.sine_fit(start, stop)
        phase = 2 * np.pi * self.frequency() * inside[0] + psi
        return float(np.degrees(np.mod(phase, 2 * np.pi)))

    def isometric_timing(self) -> dict[str, float]:
        """Time (s) and force at the first stimulus sample and at the first force maximum."""
        stim, peak = int(np.argmax(self.stimulus)), int(np.argmax(self.force))
        return {"time_stim": float(self.time[stim]), "force_stim": float(self.force[stim]),
                "time_peak": float(self.time[peak]), "force_peak": float(self.force[peak])}

    def column_sums(self) -> dict[str, float]:
        return {"time": float(self.time.sum()), "length": float(self.length.sum()),
                "force": float(self.force.sum()), "stimulus": float(self.stimulus.sum())}


def find_peaks_runs(x: np.ndarray, runs: int) -> list[tuple[int, int, int]]:
    """Peaks as (peak, start, end) indices: at least ``runs`` rising steps then at least
    ``runs`` falling steps (greedy, left to right, non-overlapping); a flat step breaks a
    run; the peak is the first maximum on ``x[start:end + 1]``."""
    steps = np.diff(x)
    steps = np.sign(steps, out=steps).astype(np.int8) + 1  # one byte per step: fast, lean
    text = np.frombuffer(b"-0+", dtype=np.uint8)[steps].tobytes().decode("ascii")
    found = []
    for m in re.finditer(rf"\+{{{runs},}}-{{{runs},}}", text):
        start, end = m.start(), m.end()
        found.append((start + int(np.argmax(x[start:end + 1])), start, end))
    return found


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
    if unknown:  # a unit of the table (_units) is converted exactly and says nothing
        how = (f"unknown unit(s) {', '.join(map(repr, unknown))} are taken as mm and mN for "
               "work and power")
        where = f"{file}:{line}" if line else file
        warnings.warn(f"{where}: non-standard units ({', '.join(odd)}; expected mm and mN): "
                      f"{how}", UserWarning, stacklevel=3)
