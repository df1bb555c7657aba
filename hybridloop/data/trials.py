"""Series of trials: folder import, run order, summaries and time correction (workloopR's
``read_ddf_dir``, ``read_analyze_wl_dir``, ``get_wl_metadata``, ``summarize_wl_trials`` and
``time_correct``).

* A folder is expanded to its files matching a shell pattern (``*.ddf`` by default; not
  recursive, as ``read_ddf_dir``); ``metadata`` lists files recursively, as
  ``get_wl_metadata`` does.
* ``time_correct`` removes the linear drift between the first and the last trial in run
  order, ``Q_i − (Q_last − Q_first)/(t_last − t_first)·(t_i − t_first)``, from the mean
  work and the mean net power alike; it assumes the first and last trials repeat one
  protocol (workloopR's caveat).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from pathlib import Path

from ..core.errors import HybridloopError
from .recording import Recording, fatigue_drift

SORT_KEYS = ("file", "time")


def expand_paths(paths: Iterable[str | Path], pattern: str = "*.ddf") -> list[Path]:
    """Files as given, folders replaced by their files matching ``pattern`` (by name)."""
    out: list[Path] = []
    for raw in paths:
        path = Path(raw)
        if path.is_dir():
            found = sorted(p for p in path.glob(pattern) if p.is_file())
            if not found:
                raise HybridloopError(f"{path}: no file matches {pattern!r} (--pattern)")
            out.extend(found)
        else:
            out.append(path)
    return out


def order(names: Sequence[str], times: Sequence[float], sort_by: str | None) -> list[int]:
    """Indices in the order asked: as given (None), by file name, or by recording time."""
    if sort_by is None:
        return list(range(len(names)))
    if sort_by == "file":
        return sorted(range(len(names)), key=lambda i: (Path(names[i]).name, names[i]))
    if sort_by == "time":
        return sorted(range(len(names)), key=lambda i: times[i])
    raise HybridloopError(f"--sort-by must be one of {', '.join(SORT_KEYS)}, got {sort_by!r}")


def summary_row(rec: Recording, mean_work: float, mean_net_power: float,
                phase_percent: float | None, time: float | None) -> dict:
    """One trial as ``summarize_wl_trials`` reports it (work J, power W, phase %)."""
    train = rec.stimulus_train
    return {"file": rec.name, "cycle_frequency": rec.frequency(),
            "amplitude": rec.amplitude, "phase_percent": phase_percent,
            "stimulus_pulses": train.get("pulses"), "stimulus_frequency": train.get("frequency"),
            "time": time, "mean_work": mean_work, "mean_net_power": mean_net_power}


def time_correct(rows: list[dict]) -> dict | None:
    """Add ``time_corrected_mean_work`` and ``time_corrected_mean_net_power`` to summary
    rows in run order (by ``time``); returns the drifts, or None when the trials do not
    span a time (fewer than two, or all at one time)."""
    ranked = sorted(rows, key=lambda r: r["time"])
    if len(ranked) < 2 or not ranked[-1]["time"] > ranked[0]["time"]:
        return None
    times = [r["time"] for r in ranked]
    work = fatigue_drift([r["mean_work"] for r in ranked], times)
    power = fatigue_drift([r["mean_net_power"] for r in ranked], times)
    for r, w, p in zip(ranked, work["corrected"], power["corrected"], strict=True):
        r["time_corrected_mean_work"], r["time_corrected_mean_net_power"] = w, p
    return {"work": {k: v for k, v in work.items() if k != "corrected"},
            "net_power": {k: v for k, v in power.items() if k != "corrected"},
            "order": [r["file"] for r in ranked]}


def metadata(folder: str | Path, pattern: str = "*.ddf") -> list[dict]:
    """Files under ``folder`` (recursively) matching ``pattern``, oldest first: path, name,
    size (bytes) and modification, status-change and access times (Unix s)."""
    root = Path(folder)
    if not root.is_dir():
        raise HybridloopError(f"{root}: not a folder")
    rows = []
    for path in sorted(p for p in root.rglob(pattern) if p.is_file()):
        st = os.stat(path)
        rows.append({"path": str(path), "name": path.name, "size": st.st_size,
                     "mtime": st.st_mtime, "ctime": st.st_ctime, "atime": st.st_atime})
    return sorted(rows, key=lambda r: r["mtime"])
