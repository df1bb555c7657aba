"""Timing and force of isometric twitches and tetani, as workloopR's ``isometric_timing``.

Definitions (workloopR, ``isometric_timing``; facts, not code, taken from it):

* the stimulus sample is the first maximum of the stimulus channel, the peak the first
  maximum of the force;
* a set point of ``p`` percent is the force ``F_stim + p/100 · (F_peak − F_stim)``;
* its rising time is that of the *first* sample of the recording whose force exceeds it,
  its relaxing time that of the *last* such sample (so a set point is located on the whole
  trace, not only after the stimulus: a noisy baseline above a low set point would be
  found before the stimulus, as workloopR does);
* defaults: rising 10 and 90 %, relaxing 90 and 50 %; a tetanus gets no relaxation set
  points unless they are asked for (workloopR gives none).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..core.errors import HybridloopError
from .recording import Recording

RISE_DEFAULT = (10.0, 90.0)
RELAX_DEFAULT = (90.0, 50.0)


def parse_percentages(text: str, option: str) -> tuple[float, ...]:
    """``"10,90"`` → (10.0, 90.0); each strictly between 0 and 100; ``""`` → ()."""
    if not text.strip():
        return ()
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise HybridloopError(f"{option}: expected comma-separated percentages such as "
                              f"10,90, got {text!r}") from None
    check_percentages(values, option)
    return values


def check_percentages(values: Sequence[float], option: str) -> None:
    bad = [v for v in values if not 0.0 < v < 100.0]
    if bad:
        raise HybridloopError(f"{option}: percentages must lie strictly between 0 and 100, "
                              f"got {', '.join(f'{v:g}' for v in bad)}")


def isometric_timing(rec: Recording, rise: Sequence[float] = RISE_DEFAULT,
                     relax: Sequence[float] | None = None) -> dict:
    """Stimulus and peak time (s) and force, and the time and force at the set points.

    Returns ``{"file", "kind", "stimulus_time", "stimulus_force", "peak_time",
    "peak_force", "rise": [{"percent", "time", "force"}], "relaxation": [...]}``; a set
    point no sample exceeds has time and force None. ``relax=None`` is (90, 50) for a
    twitch and () for a tetanus.
    """
    if relax is None:
        relax = () if rec.kind == "tetanus" else RELAX_DEFAULT
    check_percentages(list(rise), "rise")
    check_percentages(list(relax), "relax")
    if not np.any(rec.stimulus > 0):
        raise HybridloopError(f"{rec.name}: the stimulus channel is never on: no stimulus "
                              "time for the isometric timing")
    stim, peak = int(np.argmax(rec.stimulus)), int(np.argmax(rec.force))
    f_stim, f_peak = float(rec.force[stim]), float(rec.force[peak])
    return {"file": rec.file, "kind": rec.kind,
            "stimulus_time": float(rec.time[stim]), "stimulus_force": f_stim,
            "peak_time": float(rec.time[peak]), "peak_force": f_peak,
            "rise": [_set_point(rec, p, f_stim, f_peak, first=True) for p in rise],
            "relaxation": [_set_point(rec, p, f_stim, f_peak, first=False) for p in relax],
            "units": {"time": "s", "force": rec.units["force"]}}


def _set_point(rec: Recording, percent: float, f_stim: float, f_peak: float,
               first: bool) -> dict:
    level = f_stim + percent / 100.0 * (f_peak - f_stim)
    above = np.flatnonzero(rec.force > level)
    if above.size == 0:
        return {"percent": percent, "time": None, "force": None}
    k = int(above[0] if first else above[-1])
    return {"percent": percent, "time": float(rec.time[k]), "force": float(rec.force[k])}
