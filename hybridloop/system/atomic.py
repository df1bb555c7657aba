"""Files replaced atomically: written to a hidden temporary sibling, then renamed onto the
name (``os.replace``), so a reader, an error or a signal never sees a half-written file.

Run folders are atomic as a whole (``system.outdir``); this is for single files written
outside one: a sweep's ``sweep.json``, ``sweep.csv`` and maps, ``poincare --png``,
``analyze --out``, the schema reference in a README.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path


def temporary_for(path: Path) -> Path:
    """The hidden sibling ``.<name>.<pid>.tmp`` that becomes ``path``."""
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


@contextlib.contextmanager
def replaced(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path``, on any exception
    (a signal's included) it is removed and ``path`` is left as it was."""
    path = Path(path)
    tmp = temporary_for(path)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def write_text(path: str | Path, text: str, *, newline: str | None = None) -> Path:
    """Replace ``path`` by ``text`` atomically (``newline`` as for ``open``)."""
    path = Path(path)
    with replaced(path) as tmp, open(tmp, "w", newline=newline) as handle:
        handle.write(text)
    return path
