"""One progress bar over a sweep's points: done, running, failed and the time left.

On a terminal the bar is redrawn in place; otherwise one line per finished point (logs of
batch jobs stay readable). Silent with ``quiet``.
"""

from __future__ import annotations

import sys
import time
from typing import Any


class SweepProgress:
    def __init__(self, total: int, quiet: bool = False, stream=None):
        self.total = total
        self.quiet = quiet
        self.stream = stream or sys.stderr
        self.done = self.failed = self.running = 0
        self.resumed = 0
        self._t0 = time.perf_counter()
        self._finished_here = 0

    def start(self, done: int, todo: int) -> None:
        self.done = self.resumed = done
        self._t0 = time.perf_counter()
        if done and not self.quiet:
            print(f"sweep: {done} of {self.total} points already done; running {todo}",
                  file=self.stream, flush=True)
        self._show()

    def update(self, record: dict[str, Any], running: int = 0) -> None:
        self._finished_here += 1
        if record["status"] == "done":
            self.done += 1
        else:
            self.failed += 1
            if not self.quiet:
                self._clear()
                print(f"sweep: point {record.get('index', '?')} failed: {record['error']}",
                      file=self.stream, flush=True)
        self.running = running
        self._show()

    def eta_s(self) -> float | None:
        left = self.total - self.done - self.failed
        if not self._finished_here:
            return None
        return (time.perf_counter() - self._t0) / self._finished_here * left

    def line(self) -> str:
        finished = self.done + self.failed
        width = 24
        filled = round(width * finished / self.total) if self.total else width
        eta = self.eta_s()
        eta_text = "ETA --" if eta is None else f"ETA {_clock(eta)}"
        return (f"sweep [{'#' * filled}{'.' * (width - filled)}] {finished}/{self.total}: "
                f"{self.done} done, {self.running} running, {self.failed} failed, {eta_text}")

    def _show(self) -> None:
        if self.quiet:
            return
        if self.stream.isatty():
            print("\r" + self.line() + "\033[K", end="", file=self.stream, flush=True)
        elif self._finished_here:
            print(self.line(), file=self.stream, flush=True)

    def _clear(self) -> None:
        if self.stream.isatty():
            print("\r\033[K", end="", file=self.stream)

    def finish(self) -> None:
        if not self.quiet and self.stream.isatty():
            print(file=self.stream, flush=True)


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"
