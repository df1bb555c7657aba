"""Cycles at phase 0 of the fitted sine, and which cycle a stimulus train drives.

``cycles = "sine"``: the length of the whole record is fitted by least squares with
``L ≈ c + A sin(2πf t + ψ)`` (f: the protocol's frequency, else the fitted one, see
``Recording.frequency``); cycle boundaries are the times where ``2πf t + ψ`` is a multiple
of 2π (rest length, lengthening), each placed on the nearest sample. Only whole cycles are
kept: a boundary must lie within the record (half a sample of tolerance at either end),
so a record of k periods gives k − 1 whole cycles, or k when it starts and ends at phase 0.
Needs no peak detection, so short records (a few periods) split as well as long ones.

A stimulus train (pulses less than a quarter cycle apart) drives the cycle that holds its
middle, half-way between its first rising edge and the end of its last pulse: a train that
starts one sample before a boundary drives the cycle after it. Phases are taken modulo 2π,
so such a train's phase is just below 360°.

Pulse durations (twitch sources): with ``spike_interval`` Δ > 0 a pulse of duration d is a
train of ``ceil(d/Δ)`` spikes at its rising edge and every Δ after it while the pulse lasts;
with Δ = 0 each pulse is one spike at its rising edge.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.errors import DataFileError
from ..core.phase import TWO_PI, phase_grid


def sine_cycle_bounds(rec) -> list[tuple[int, int]]:
    """``(start, stop)`` sample ranges of the whole cycles between phase-0 crossings (the
    convention of ``Recording.cycle_bounds``: the split sample precedes ``start``)."""
    n = len(rec)
    if n < 8:
        raise DataFileError(f"{n} samples are too few to split into cycles", file=rec.file)
    omega = TWO_PI * rec.frequency()
    _, amplitude, psi = rec.sine_fit(0, n)
    if not amplitude > 0:
        raise DataFileError("the length does not oscillate: no sine cycles", file=rec.file)
    return phase_zero_bounds(rec, omega, psi)


def phase_zero_bounds(rec, omega: float, psi: float) -> list[tuple[int, int]]:
    """Whole cycles between the times where ``omega·t + psi`` is a multiple of 2π."""
    half = 0.5 / rec.sample_rate
    first = math.ceil((omega * (rec.time[0] - half) + psi) / TWO_PI)
    last = math.floor((omega * (rec.time[-1] + half) + psi) / TWO_PI)
    crossings = (TWO_PI * np.arange(first, last + 1) - psi) / omega
    splits = [_nearest(rec.time, t) for t in crossings]
    bounds = [(a + 1, b + 1) for a, b in zip(splits[:-1], splits[1:], strict=False) if b > a]
    if not bounds:
        periods = (rec.time[-1] - rec.time[0]) * omega / TWO_PI
        raise DataFileError(f"no whole cycle in {periods:.2f} periods", file=rec.file)
    return bounds


def phase_average(rec, bounds: list[tuple[int, int]], omega: float, psi: float,
                  values: np.ndarray, n_phase: int) -> np.ndarray:
    """Mean over the cycles ``bounds`` of ``values`` at phases ``2πk/n`` (phase of sample
    i: ``omega·t_i + psi``; periodic linear interpolation within each cycle)."""
    grid = phase_grid(n_phase)
    rows = []
    for s, e in bounds:
        ph = np.mod(omega * rec.time[s:e] + psi, TWO_PI)
        order = np.argsort(ph)
        rows.append(np.interp(grid, ph[order], values[s:e][order], period=TWO_PI))
    return np.mean(rows, axis=0)


def _nearest(time: np.ndarray, t: float) -> int:
    k = int(np.clip(np.searchsorted(time, t), 1, time.size - 1))
    return k if abs(time[k] - t) < abs(time[k - 1] - t) else k - 1


def pulses(rec) -> tuple[np.ndarray, np.ndarray]:
    """Rising-edge times and end times (first sample back below 0.5; the record's end plus
    one sample for a pulse still on) of every stimulus pulse (computed once per recording:
    every cycle asks, and the cost must stay linear in the recording's length)."""
    cached = rec.__dict__.get("_pulses")
    if cached is None:
        cached = rec.__dict__["_pulses"] = _pulses(rec)
    return cached


def _pulses(rec) -> tuple[np.ndarray, np.ndarray]:
    on = rec.stimulus > 0.5
    rise = np.flatnonzero(on & ~np.concatenate([[False], on[:-1]]))
    fall = np.flatnonzero(~on & np.concatenate([[False], on[:-1]]))
    time = np.append(rec.time, rec.time[-1] + 1 / rec.sample_rate)
    nxt = np.searchsorted(fall, rise, side="right")  # the first fall after each rise
    ends = time[np.append(fall, time.size - 1)[nxt]]
    return rec.time[rise], ends


def trains(rec) -> list[tuple[float, float]]:
    """(first rising edge, end of last pulse) of every train: pulses less than a quarter
    cycle apart belong to one train (each pulse is a train when f is unknown); cached."""
    cached = rec.__dict__.get("_trains")
    if cached is None:
        cached = rec.__dict__["_trains"] = _trains(rec)
    return cached


def _trains(rec) -> list[tuple[float, float]]:
    rise, end = pulses(rec)
    if rise.size == 0:
        return []
    try:
        gap = 0.25 / rec.frequency()
    except DataFileError:
        gap = 0.0
    new = np.concatenate([[True], np.diff(rise) > gap]) if gap else np.ones(rise.size, bool)
    heads = np.flatnonzero(new)
    tails = np.concatenate([heads[1:], [rise.size]]) - 1
    return [(float(rise[h]), float(end[t])) for h, t in zip(heads, tails, strict=True)]


def trains_in(rec, start: int, stop: int) -> np.ndarray:
    """First-rising-edge times of the trains that drive the cycles ``start:stop``: their
    middles lie in ``[t[start − 1], t[stop − 1])`` (split sample to next split sample)."""
    lo = rec.time[max(start - 1, 0)]
    hi = rec.time[stop - 1]
    spans, middle = _train_spans(rec)
    first, last = np.searchsorted(middle, [lo, hi], side="left")  # middles in [lo, hi)
    return spans[first:last, 0]


def _train_spans(rec) -> tuple[np.ndarray, np.ndarray]:
    """The trains as an (n, 2) array and their middles (in time order), once per recording:
    every cycle asks, and converting the list each time made long recordings quadratic."""
    cached = rec.__dict__.get("_train_spans")
    if cached is None:
        spans = np.asarray(trains(rec), dtype=float).reshape(-1, 2)
        cached = rec.__dict__["_train_spans"] = (spans, spans.sum(axis=1) / 2)
    return cached


def train_spikes(rec, first: float, until: float, spike_interval: float = 0.0) -> np.ndarray:
    """Spike times (s) of the pulses rising in ``[first, until)``: one per pulse, or with
    ``spike_interval`` > 0 (s) one every interval through each pulse."""
    rise, end = pulses(rec)
    keep = (rise >= first) & (rise < until)
    if spike_interval <= 0:
        return rise[keep]
    out = []
    for r, e in zip(rise[keep], end[keep], strict=True):
        count = max(1, math.ceil((e - r) / spike_interval - 1e-9))
        out.extend(r + spike_interval * np.arange(count))
    return np.asarray(out, dtype=float)


def longest_pulse(rec) -> float:
    """Duration (s) of the longest stimulus pulse (0 without pulses)."""
    rise, end = pulses(rec)
    return float(np.max(end - rise)) if rise.size else 0.0
