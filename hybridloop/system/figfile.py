"""Figures written outside a run folder (``poincare --png``, ``analyze --out``), atomically.

The place is checked, the figure written to a temporary file and renamed, so an error or a
signal leaves no half-written PNG, and an unwritable place is one line naming the option."""

from __future__ import annotations

import tempfile
from pathlib import Path

from ..core.errors import HybridloopError
from .atomic import replaced


def save_figure(fig, path: Path, option: str) -> Path:
    """Save ``fig`` as ``path`` (PNG, 130 dpi) and close it."""
    import matplotlib.pyplot as plt

    path = Path(path)
    try:
        prepare_folder(path.parent, option, probe=False)  # the write itself is the test
        if path.is_dir():
            raise HybridloopError(f"{option} {path}: is a folder, expected a file name")
        with replaced(path) as tmp:
            fig.savefig(tmp, dpi=130, bbox_inches="tight", format="png")
    except OSError as exc:
        raise HybridloopError(f"{option} {path}: cannot write the figure "
                              f"({exc.strerror or exc})") from None
    finally:
        plt.close(fig)
    return path


def prepare_folder(folder: Path, option: str, probe: bool = True) -> None:
    """Create ``folder`` (and parents) or raise one line naming ``option``; with ``probe``,
    also check that it takes files, for a caller about to do work before it writes."""
    for parent in [folder, *folder.parents]:
        if parent.exists():
            if not parent.is_dir():
                raise HybridloopError(f"{option} {folder}: {parent} is a file, not a folder")
            break
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise HybridloopError(f"{option} {folder}: cannot create the folder "
                              f"({exc.strerror or exc})") from None
    if not probe:
        return
    # an existing folder may still refuse files (permissions, /proc, a read-only mount):
    # find out now, before the work whose figure it would hold
    try:
        tempfile.TemporaryFile(dir=folder).close()
    except OSError as exc:
        raise HybridloopError(f"{option} {folder}: cannot write in the folder "
                              f"({exc.strerror or exc})") from None
