"""Progress display for long runs (rich, a declared dependency); silent when quiet."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator


class Progress:
    """``with progress.task("basis loops", total=10) as advance: advance()``.

    Uses rich when standard error is a terminal and falls back to one line per 10 %.
    """

    def __init__(self, quiet: bool = False):
        self.quiet = quiet

    @contextlib.contextmanager
    def task(self, description: str, total: float) -> Iterator:
        if self.quiet:
            yield lambda n=1: None
            return
        if sys.stderr.isatty():
            from rich.progress import Progress as RichProgress

            with RichProgress(transient=False) as bar:
                task_id = bar.add_task(description, total=total)
                yield lambda n=1: bar.advance(task_id, n)
            return
        state = {"done": 0.0, "shown": -1}

        def advance(n: float = 1) -> None:
            state["done"] += n
            tenth = int(10 * state["done"] / total) if total else 10
            if tenth != state["shown"]:
                state["shown"] = tenth
                # counts, not only %: a task that ends early (a steady state) is not a stall
                print(f"{description}: {state['done']:g} of at most {total:g} "
                      f"({min(100, 10 * tenth)}%)", file=sys.stderr, flush=True)

        yield advance

    def note(self, message: str) -> None:
        if not self.quiet:
            print(message, file=sys.stderr, flush=True)


QUIET = Progress(quiet=True)
