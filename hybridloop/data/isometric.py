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

Checks on the recording first (``check_isometric``): the stimulus must come on, and the
length must stay put. A .ddf whose protocol is a work loop is refused, and so is any
recording whose length moves by more than ``MOVING_LENGTH`` (0.1 mm between its 0.5th and
99.5th percentiles: the isometric fixtures move by 0.01-0.08 mm, the work loops by 6 mm;
the percentiles ignore a stray sample such as a trailing 0). The functions take any
object with the ``Recording`` attributes they read, so this module does not import
``recording`` (which uses it).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..core.errors import DataFileError, HybridloopError

RISE_DEFAULT = (10.0, 90.0)
RELAX_DEFAULT = (90.0, 50.0)
MOVING_LENGTH = 1e-4  # m: a robust length range above this is not isometric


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


def check_isometric(rec) -> None:
    """Refuse a recording that is not isometric: no stimulus, a work-loop protocol, or a
    length that moves (``DataFileError`` naming the file and what was found)."""
    if not np.any(rec.stimulus > 0):
        raise DataFileError("the stimulus channel is never on: no stimulus time for the "
                            "isometric timing", file=rec.file)
    unit = rec.units["length"]
    lo, hi = np.percentile(rec.length, [0.5, 99.5])
    moved = (hi - lo) * rec.si_factors()[0]
    if rec.kind == "workloop" or moved > MOVING_LENGTH:
        what = "a work-loop protocol, " if rec.kind == "workloop" else ""
        raise DataFileError(f"the length moves (range {hi - lo:.4g} {unit}, "
                            f"{what}more than {MOVING_LENGTH * 1e3:g} mm): not an isometric "
                            "twitch or tetanus", file=rec.file)


def isometric_timing(rec, rise: Sequence[float] = RISE_DEFAULT,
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
    check_isometric(rec)
    stim, peak = int(np.argmax(rec.stimulus)), int(np.argmax(rec.force))
    f_stim, f_peak = float(rec.force[stim]), float(rec.force[peak])
    return {"file": rec.file, "kind": rec.kind,
            "stimulus_time": float(rec.time[stim]), "stimulus_force": f_stim,
            "peak_time": float(rec.time[peak]), "peak_force": f_peak,
            "rise": [_set_point(rec, p, f_stim, f_peak, first=True) for p in rise],
            "relaxation": [_set_point(rec, p, f_stim, f_peak, first=False) for p in relax],
            "units": {"time": "s", "force": rec.units["force"]}}


def _set_point(rec, percent: float, f_stim: float, f_peak: float,
               first: bool) -> dict:
    level = f_stim + percent / 100.0 * (f_peak - f_stim)
    above = np.flatnonzero(rec.force > level)
    if above.size == 0:
        return {"percent": percent, "time": None, "force": None}
    k = int(above[0] if first else above[-1])
    return {"percent": percent, "time": float(rec.time[k]), "force": float(rec.force[k])}
