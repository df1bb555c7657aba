"""Target files of a fit: a CSV of ``t`` and ``force``, or a recording (``.ddf``, or a CSV
with length and stimulus columns) whose own length and stimulus drive the model.

A ``t``/``force`` CSV: ``t`` is measured from the start of the compared cycles
(``analysis.cycles``), in the scenario's units unless the target names ``units``; other
columns are ignored. A recording is read by the project's one data path (``data.read``)
in the units of ``[data]``'s table (``data.units``), its cycles cut by the sine definition
and kept by the ``keep`` grammar of ``data.cycles``. Units named by a target are converted
to SI, then to model units by the target's ``scale`` (one model unit in s, m, N).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..core.errors import DataFileError
from ..data.csvread import read_header, read_rows
from ..data.units import si_factor

# header cells that make a CSV a recording (the aliases data.recording reads)
_RECORDING_COLUMNS = ("length", "position", "stimulus", "stim")


@dataclass(frozen=True)
class RecordedTarget:
    """A recording in model units: every sample (what drives the model), and the kept
    cycles' sample ranges ``[start, stop)`` (what the residual compares)."""

    time: np.ndarray
    length: np.ndarray
    force: np.ndarray
    stimulus: np.ndarray
    cycles: tuple[tuple[int, int], ...]

    @property
    def kept(self) -> np.ndarray:
        """Indices of the kept cycles' samples, in order."""
        return np.concatenate([np.arange(a, b) for a, b in self.cycles])


def factors(units: dict | None, scale: dict | None) -> dict[str, float]:
    """Model units per file unit, per quantity: ``si_factor(unit) / scale`` for the units
    a target names, 1 for the others."""
    units, scale = units or {}, scale or {}
    return {k: (si_factor(k, units[k]) / scale.get(k, 1.0) if k in units else 1.0)
            for k in ("time", "length", "force")}


def is_recording(path: Path, item: dict | None = None) -> bool:
    """A ``.ddf``, a target with kept cycles (``keep``), or a CSV whose header names a
    length or stimulus column."""
    if path.suffix.lower() == ".ddf" or (item or {}).get("keep") is not None:
        return True
    if not path.is_file():
        return False
    return any(h.strip().lower() in _RECORDING_COLUMNS for h in read_header(path))


def load_target(path: Path, item: dict) -> tuple[np.ndarray, np.ndarray] | RecordedTarget:
    """The target ``item`` (a fit target's table) reads from ``path``: (t, force) in model
    units, or a ``RecordedTarget``."""
    if is_recording(path, item):
        return read_recorded(path, item.get("units"), item.get("scale"),
                             item.get("keep") or "")
    t, force = read_target(path)
    f = factors(item.get("units"), item.get("scale"))
    return t * f["time"], force * f["force"]


def read_target(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(t, force) of a target CSV: a header naming ``t`` and ``force`` (other columns are
    ignored), increasing times."""
    if not path.is_file():
        raise DataFileError("no such file (a target CSV with columns t and force)",
                            file=str(path))
    header = read_header(path)
    names = [h.strip().lower() for h in header]
    for column in ("t", "force"):
        if column not in names:
            raise DataFileError(f"expected a column '{column}' in the header (a target CSV "
                                f"has columns t and force), got {', '.join(header)}",
                                file=str(path), line=1)
    table = read_rows(path, header)
    if table.shape[0] < 2:
        raise DataFileError("expected at least two samples below the header", file=str(path))
    t, force = table[:, names.index("t")], table[:, names.index("force")]
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(force))):
        bad = int(np.flatnonzero(~(np.isfinite(t) & np.isfinite(force)))[0])
        raise DataFileError("expected finite numbers", file=str(path), line=bad + 2)
    if np.any(np.diff(t) <= 0):
        bad = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise DataFileError("times must increase from row to row", file=str(path),
                            line=bad + 3)
    return t, force


def read_recorded(path: Path, units: dict | None, scale: dict | None,
                  keep: str) -> RecordedTarget:
    """A recording target in model units. A CSV is read in the units the target names
    (``[data]``'s defaults s, mm, mN otherwise, and then no conversion: the file is in
    model units); a ``.ddf`` in its own units, always converted (to SI, then by ``scale``)."""
    import warnings

    from ..data.cycles import select_cycles
    from ..data.read import read_recording

    units = dict(units or {})
    ddf = path.suffix.lower() == ".ddf"
    options = {} if ddf else {f"{k}_unit": v for k, v in units.items()}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # magnitudes: the model's units are not mm and mN
        rec = read_recording(path, **options)
        if ddf:
            units = dict(rec.units)
        f = factors(units, scale)
        if not ddf and "time" in units:  # read_csv has converted the time to s already
            f["time"] = 1.0 / (scale or {}).get("time", 1.0)
        rec = replace(rec, time=rec.time * f["time"], length=rec.length * f["length"],
                      force=rec.force * f["force"], sample_rate=rec.sample_rate / f["time"],
                      cycle_frequency=(rec.cycle_frequency / f["time"]
                                       if rec.cycle_frequency else None),
                      amplitude=None)
        selection = select_cycles(rec, "sine", keep or None, key="keep")
    return RecordedTarget(rec.time, rec.length, rec.force, rec.stimulus,
                          tuple(selection.kept_bounds))
