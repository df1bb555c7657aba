"""The numeric table of a CSV recording, read fast and lean, with errors that name the line.

NumPy's C reader (``np.loadtxt``) parses the rows straight into one float array; only when
it fails is the file read again row by row (``csv`` module) to find and name the first
bad line, so a correct file costs one pass and about its table's size in memory (a 200 s
recording at 10 kHz, four columns: 64 MB, read in about a second).
"""

from __future__ import annotations

import csv
import warnings
from pathlib import Path

import numpy as np

from ..core.errors import DataFileError


def read_rows(path: Path, header: list[str]) -> np.ndarray:
    """The ``(rows, columns)`` float table below the header of a CSV file; blank lines
    (a trailing one) are skipped. Raises ``DataFileError`` naming the file and line."""
    try:
        with warnings.catch_warnings():  # a table without rows is reported by the caller
            warnings.simplefilter("ignore")
            table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, comments=None,
                               quotechar='"', encoding="utf-8")
    except (ValueError, UnicodeDecodeError):
        _raise_first_bad_row(path, header)
        raise  # unreachable: the slow pass finds what the fast one refused
    if table.shape[0] and table.shape[1] != len(header):
        _raise_first_bad_row(path, header)
    return table


def read_header(path: Path) -> list[str]:
    """The cells of the first row."""
    try:
        with open(path, newline="", encoding="utf-8", errors="replace") as fh:
            first = next(csv.reader(fh), None)
    except OSError as exc:
        raise DataFileError(f"cannot read file ({exc.strerror})", file=str(path)) from None
    if not first:
        raise DataFileError("empty file: expected a header row time,length,force[,stimulus]",
                            file=str(path), line=1)
    return first


def _raise_first_bad_row(path: Path, header: list[str]) -> None:
    """Read the rows one by one and raise the error of the first bad one."""
    with open(path, newline="", encoding="utf-8", errors="replace") as fh:
        rows = csv.reader(fh)
        next(rows)
        for i, row in enumerate(rows, start=2):
            if not any(cell.strip() for cell in row):
                continue
            if len(row) != len(header):
                raise DataFileError(f"expected {len(header)} cells, got {len(row)}",
                                    file=str(path), line=i)
            for j, cell in enumerate(row):
                try:
                    float(cell)
                except ValueError:
                    raise DataFileError(f"column '{header[j].strip()}': expected a number, "
                                        f"got {cell!r}", file=str(path), line=i) from None
    raise DataFileError("cannot parse the table (not UTF-8 text?)", file=str(path))
