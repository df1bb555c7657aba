"""Target files of a fit: a CSV whose header names the columns ``t`` and ``force``.

``t`` is measured from the start of the compared cycles (``analysis.cycles``) in the
scenario's time unit and ``force`` is in the model's force unit; other columns are ignored.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.errors import DataFileError
from ..data.csvread import read_header, read_rows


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
