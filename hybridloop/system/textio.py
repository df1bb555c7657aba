"""Safe reading of the text files users hand over: scenario TOML and CSV recordings.

Each reason a file is not readable text gets one line naming the file (and the line):
a folder or a device where a file is expected, a file too large to be a scenario, a
UTF-8 byte-order mark, a NUL byte (binary data), bytes that are not UTF-8, and a line
longer than any recording's. ``finite_table`` names the first NaN or infinite sample.
"""

from __future__ import annotations

import codecs
import os
import stat
from collections.abc import Callable
from pathlib import Path

import numpy as np

MAX_LINE = 1_000_000  # characters: far above any header or data row (a CSV row is ~50)
MAX_CSV_LINE = 100_000  # below the csv module's field limit (131072): one line, never _csv.Error
MAX_SCENARIO_BYTES = 10_000_000  # a scenario is a few kB; a larger file is not one


def read_text(path: Path, error: Callable[..., Exception], *, what: str = "file",
              max_bytes: int | None = None, max_line: int = MAX_LINE) -> str:
    """The file's text, or ``error(message, line=...)`` (one line) when it is not UTF-8
    text. ``error`` is the caller's exception factory (``ScenarioError``-like or
    ``DataFileError``-like: a callable taking ``message`` and an optional ``line``)."""
    return _checked_text(_read_bytes(path, error, what, max_bytes), error, max_line)


def check_text_file(path: Path, error: Callable[..., Exception], *, what: str = "file",
                    max_line: int = MAX_LINE) -> None:
    """The checks of ``read_text`` without keeping the text (a fast reader parses the file
    itself afterwards: the bytes are released here)."""
    _checked_text(_read_bytes(path, error, what, None), error, max_line)


def _checked_text(data: bytes, error, max_line: int) -> str:
    if data.startswith(codecs.BOM_UTF8):
        raise error("starts with a UTF-8 byte-order mark; expected plain UTF-8 (save it "
                    "without BOM)", line=1)
    if data[:2] in (codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE):
        raise error("is UTF-16 text (byte-order mark); expected UTF-8", line=1)
    nul = data.find(b"\0")
    if nul >= 0:
        raise error(f"holds a NUL byte (offset {nul}): binary data, expected UTF-8 text",
                    line=data.count(b"\n", 0, nul) + 1)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})",
                    line=data.count(b"\n", 0, exc.start) + 1) from None
    _check_lines(data, error, max_line)
    return text


def _read_bytes(path: Path, error, what: str, max_bytes: int | None) -> bytes:
    try:
        info = os.stat(path)
    except OSError as exc:
        raise error(f"cannot read {what} ({exc.strerror})") from None
    if stat.S_ISDIR(info.st_mode):
        raise error(f"is a folder; expected a {what}")
    if not stat.S_ISREG(info.st_mode):
        raise error(f"is not a regular file (a device, pipe or socket); expected a {what}")
    if max_bytes is not None and info.st_size > max_bytes:
        raise error(f"is {info.st_size:,} bytes long; a {what} has at most {max_bytes:,}")
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError as exc:
        raise error(f"cannot read {what} ({exc.strerror})") from None


def _check_lines(data: bytes, error, max_line: int) -> None:
    """The longest line (in bytes, vectorised: a 2-million-line recording costs ~10 ms)."""
    newlines = np.flatnonzero(np.frombuffer(data, dtype=np.uint8) == ord("\n"))
    lengths = np.diff(np.concatenate(([-1], newlines, [len(data)]))) - 1
    longest = int(np.argmax(lengths))
    if lengths[longest] > max_line:
        raise error(f"line of {int(lengths[longest]):,} characters; expected at most "
                    f"{max_line:,}", line=longest + 1)


def finite_table(table: np.ndarray, columns: list[str], first_line: list[int] | int,
                 error) -> None:
    """Raise ``error(message, line=...)`` at the first NaN or infinite cell of ``table``.

    ``first_line`` is the file line of each row (a list) or of row 0 (an int, rows
    consecutive)."""
    bad = np.argwhere(~np.isfinite(table))
    if bad.size == 0:
        return
    row, col = (int(v) for v in bad[0])
    line = first_line[row] if isinstance(first_line, list) else first_line + row
    raise error(f"column '{columns[col]}': {table[row, col]} is not a finite sample "
                "(NaN and infinite values cannot be integrated into work)", line=line)
