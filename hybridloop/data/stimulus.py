"""Stimulus pulses and trains of a recording, and which cycle a train drives.

A pulse is a run of stimulus samples above 0.5: it starts at its rising edge and ends at
the first sample back below 0.5 (the record's end plus one sample for a pulse still on).
Pulses less than a quarter cycle apart belong to one train (each pulse is a train when the
cycle frequency is unknown).

A train drives the cycle that holds its middle, half-way between its first rising edge and
the end of its last pulse: a train that starts one sample before a cycle boundary drives
the cycle after it. Phases are taken modulo 2π, so such a train's phase is just below 360°.

Pulse durations (twitch sources): with ``spike_interval`` Δ > 0 a pulse of duration d is a
train of ``ceil(d/Δ)`` spikes at its rising edge and every Δ after it while the pulse lasts;
with Δ = 0 each pulse is one spike at its rising edge.

Pulses and trains are computed once per recording (``Recording.memo``): every cycle asks,
and the cost must stay linear in the recording's length. The functions take any object
with the ``Recording`` attributes they read (time, stimulus, sample_rate, frequency, memo),
so this module does not import ``recording`` (which imports it).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..core.errors import DataFileError


class Pulses(NamedTuple):
    """Rising-edge times and end times (s) of every stimulus pulse, in time order."""

    rise: np.ndarray
    end: np.ndarray


class Train(NamedTuple):
    """One train: its first rising edge and the end of its last pulse (s)."""

    start: float
    end: float


def pulses(rec) -> Pulses:
    """Every stimulus pulse of ``rec`` (computed once per recording)."""
    return rec.memo(("pulses",), lambda: _find_pulses(rec.time, rec.stimulus,
                                                      rec.sample_rate))


def _find_pulses(time: np.ndarray, stimulus: np.ndarray, sample_rate: float) -> Pulses:
    on = stimulus > 0.5
    rise = np.flatnonzero(on & ~np.concatenate([[False], on[:-1]]))
    fall = np.flatnonzero(~on & np.concatenate([[False], on[:-1]]))
    padded = np.append(time, time[-1] + 1 / sample_rate)
    nxt = np.searchsorted(fall, rise, side="right")  # the first fall after each rise
    ends = padded[np.append(fall, padded.size - 1)[nxt]]
    return Pulses(time[rise], ends)


def _gap(rec) -> float:
    try:
        return 0.25 / rec.frequency()
    except DataFileError:  # the length does not oscillate: every pulse is a train
        return 0.0


def trains(rec) -> list[Train]:
    """Every train of ``rec`` (computed once per recording and cycle frequency)."""
    gap = _gap(rec)
    return rec.memo(("trains", gap), lambda: _group_trains(pulses(rec), gap))


def _group_trains(found: Pulses, gap: float) -> list[Train]:
    rise, end = found
    if rise.size == 0:
        return []
    new = np.concatenate([[True], np.diff(rise) > gap]) if gap else np.ones(rise.size, bool)
    heads = np.flatnonzero(new)
    tails = np.concatenate([heads[1:], [rise.size]]) - 1
    return [Train(float(rise[h]), float(end[t])) for h, t in zip(heads, tails, strict=True)]


def _train_spans(rec) -> tuple[np.ndarray, np.ndarray]:
    """The trains as an (n, 2) array and their middles (in time order), once per recording
    and frequency: converting the list for every cycle would make long recordings quadratic."""

    def spans() -> tuple[np.ndarray, np.ndarray]:
        table = np.asarray(trains(rec), dtype=float).reshape(-1, 2)
        return table, table.sum(axis=1) / 2

    return rec.memo(("train_spans", _gap(rec)), spans)


def trains_in(rec, start: int, stop: int) -> np.ndarray:
    """First-rising-edge times of the trains that drive the cycles ``start:stop``: their
    middles lie in ``[t[start − 1], t[stop − 1])`` (split sample to next split sample)."""
    lo = rec.time[max(start - 1, 0)]
    hi = rec.time[stop - 1]
    table, middle = _train_spans(rec)
    first, last = np.searchsorted(middle, [lo, hi], side="left")  # middles in [lo, hi)
    return table[first:last, 0]


def trains_in_cycles(rec, bounds: list[tuple[int, int]]) -> np.ndarray:
    """``trains_in`` of each cycle ``(start, stop)`` of ``bounds``, in order."""
    found = [trains_in(rec, s, e) for s, e in bounds]
    return np.concatenate(found) if found else np.empty(0)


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
