"""Reading recordings: the format dispatch (``.ddf`` or CSV)."""

from __future__ import annotations

from pathlib import Path

from ..core.errors import DataFileError
from .cycles import parse_keep
from .ddf import read_ddf
from .recording import Recording, read_csv

__all__ = ["parse_keep", "read_recording"]  # parse_keep: the kept cycles' grammar (cycles)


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
