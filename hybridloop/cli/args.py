"""Argument types for the command line: numbers checked when parsed, so ``--threads 0``,
``--frequency nan`` or ``--dt -1`` get argparse's one-line usage error (exit 2)."""

from __future__ import annotations

import argparse
import math

from ..core.runtime import ARCHES  # noqa: F401  (the --arch choices; _taichi imports no Taichi)


def positive_int(text: str) -> int:
    """An integer >= 1 (``--threads``, counts)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def at_least(lo: int):
    """The type of an integer option >= ``lo`` (``--n`` of a benchmark: at least 24)."""

    def integer(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {lo}, got {text!r}"
                                             ) from None
        if value < lo:
            raise argparse.ArgumentTypeError(f"expected an integer >= {lo}, got {value}")
        return value

    integer.__name__ = f"integer >= {lo}"
    return integer


def finite_float(text: str) -> float:
    """A finite number (``--section`` in degrees)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0 (``--frequency``, ``--dt``, ``--gear-ratio``)."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


class OneLineParser(argparse.ArgumentParser):
    """argparse with its usage errors on one line (the usage itself is in ``--help``)."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def check_cluster_options(args: argparse.Namespace, tasks: str) -> None:
    """``--workers`` and ``--scheduler`` exclude each other (``run`` and ``sweep``)."""
    if args.workers and args.scheduler:
        from ..core.errors import HybridloopError

        raise HybridloopError(f"--workers sizes a local cluster; with --scheduler the "
                              f"cluster's own workers run the {tasks}")
    if args.scheduler and not _scheduler_like(args.scheduler):
        from ..core.errors import HybridloopError

        raise HybridloopError(f"--scheduler {args.scheduler}: cannot connect (no such "
                              "scheduler file, nor an address like tcp://host:8786)")


def _scheduler_like(text: str) -> bool:
    """A scheduler file that exists, or text shaped like a Dask address."""
    import re
    from pathlib import Path

    return Path(text).is_file() or bool(re.fullmatch(r"(\w+://\S+|[^\s/:]+:\d+)", text))
