"""Sample files of a scenario (``length.file``): a CSV with a header row and columns t, value.

Read through ``system.textio`` (UTF-8 text, no NUL, no BOM, bounded lines) and checked cell by cell,
so every problem is one ``ScenarioError`` naming the key, the file and the line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.errors import ScenarioError
from .textio import finite_table, read_text


def read_samples(path: Path, key: str) -> tuple[np.ndarray, np.ndarray]:
    """(times, values) of the file's first two columns; at least two increasing times."""
    def error(message: str, line: int | None = None) -> ScenarioError:
        where = f"{path}:{line}" if line else str(path)
        return ScenarioError(f"{where}: {message}", key=key)

    text = read_text(path, error, what="sample file (CSV t,value)")
    rows, lines = [], []
    for number, line in enumerate(text.splitlines()[1:], start=2):
        if not line.strip():
            continue
        cells = line.split(",")
        if len(cells) < 2:
            raise error(f"expected two comma-separated cells, got {len(cells)}", number)
        try:
            rows.append([float(cells[0]), float(cells[1])])
        except ValueError:
            raise error(f"expected two numbers, got {line[:60]!r}", number) from None
        lines.append(number)
    if len(rows) < 2:
        raise error("expected a header row and at least two samples")
    table = np.array(rows)
    finite_table(table, ["t", "value"], lines, error)
    steps = np.diff(table[:, 0])
    if np.any(steps <= 0):
        raise error("times must increase from row to row",
                    lines[int(np.flatnonzero(steps <= 0)[0]) + 1])
    return table[:, 0], table[:, 1]
