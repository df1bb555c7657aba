"""SIGTERM and SIGHUP end a command like SIGINT: an exception that unwinds the run.

``Terminated`` subclasses ``KeyboardInterrupt``, so every ``except BaseException`` cleanup
(the temporary run folder) runs for all three signals, and the CLI prints one line and
exits with 128 + the signal number. ``deferred()`` holds signals back while a cleanup or a
rename that must not be cut in half is in progress, and delivers them afterwards.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator

HANDLED = ("SIGINT", "SIGTERM", "SIGHUP")
_state: dict[str, object] = {"depth": 0, "pending": None, "raised": None}


class Terminated(KeyboardInterrupt):
    """The process got SIGINT, SIGTERM or SIGHUP; ``signum`` says which."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signal.Signals(signum).name)

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name


def _handler(signum: int, frame) -> None:
    if _state["depth"]:
        _state["pending"] = signum  # delivered when the deferred block ends
        return
    _raise(signum)


def _raise(signum: int) -> None:
    _state["raised"] = signum  # remembered for ``raised()``
    raise Terminated(signum)


def raised() -> Terminated | None:
    """The interrupt a handled signal raised in this process, if one did. A library that
    catches it mid-import (Taichi turns it into an ``ImportError``) hides the signal behind
    another exception; the CLI asks here to still exit as the signal says."""
    signum = _state["raised"]
    return None if signum is None else Terminated(int(signum))  # type: ignore[call-overload]


def install() -> None:
    """Route the handled signals to ``Terminated`` (main thread only; a no-op elsewhere)."""
    for name in HANDLED:
        sig = getattr(signal, name, None)
        if sig is None:
            continue
        with contextlib.suppress(ValueError, OSError):  # not the main thread / not allowed
            signal.signal(sig, _handler)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold signals back for the block; raise ``Terminated`` after it if one came."""
    _state["depth"] = int(_state["depth"]) + 1  # type: ignore[call-overload]
    try:
        yield
    finally:
        _state["depth"] = int(_state["depth"]) - 1  # type: ignore[call-overload]
    pending = _state["pending"]
    if pending is not None and not _state["depth"]:
        _state["pending"] = None
        _raise(int(pending))  # type: ignore[call-overload]


def signum(exc: KeyboardInterrupt) -> int:
    """The signal behind an interrupt: ``Terminated``'s, else SIGINT (Python's own)."""
    return exc.signum if isinstance(exc, Terminated) else int(signal.SIGINT)


def exit_status(exc: KeyboardInterrupt) -> int:
    """128 + signal number (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP)."""
    return 128 + signum(exc)


@contextlib.contextmanager
def sigint_ignored_by_children() -> Iterator[None]:
    """Processes started in the block inherit an ignored SIGINT, so a terminal's Ctrl-C (sent
    to the whole process group) reaches only this process, which then stops them in order.
    Outside the main thread signals cannot be changed, and the block runs as it is."""
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def describe(exc: KeyboardInterrupt) -> str:
    return exc.name if isinstance(exc, Terminated) else "SIGINT"
