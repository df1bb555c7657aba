"""Reading recordings: the format dispatch and the selection of cycles to keep."""

from __future__ import annotations

import re
from pathlib import Path

from ..core.errors import DataFileError, ScenarioError
from .ddf import read_ddf
from .recording import Recording, read_csv

_KEEP = re.compile(r"^\s*(\d+)\s*:\s*(\d+)\s*$")


def read_recording(path: str | Path, fmt: str = "auto", **csv_options) -> Recording:
    """A ``.ddf`` (Aurora Scientific DMC) or ``.csv`` file; ``fmt`` "auto" goes by extension."""
    path = Path(path)
    if fmt == "auto":
        fmt = "ddf" if path.suffix.lower() == ".ddf" else "csv"
    if fmt == "ddf":
        return read_ddf(path)
    if fmt == "csv":
        return read_csv(path, **csv_options)
    raise DataFileError(f"unknown format {fmt!r} (expected ddf, csv or auto)", file=str(path))


def parse_keep(text: str, key: str = "data.keep") -> tuple[int, int] | None:
    """``"2:4"`` → (2, 4); ``""`` → None (all cycles)."""
    if not text.strip():
        return None
    match = _KEEP.match(text)
    if not match:
        raise ScenarioError(f"expected \"first:last\" cycle numbers such as \"2:4\", got "
                            f"{text!r}", key=key)
    lo, hi = int(match.group(1)), int(match.group(2))
    if lo < 1 or hi < lo:
        raise ScenarioError(f"expected 1 <= first <= last, got {text!r}", key=key)
    return lo, hi
