"""The command line as a Unix tool: signals and closed pipes end it with one line at most.

* SIGINT, SIGTERM, SIGHUP (``system.signals``): one line on stderr, exit status 128 + signal;
  the run's temporary folder is removed on the way out (nothing half-written);
* a closed stdout (``hybridloop list | head -1``): no traceback, no message, exit status
  141 = 128 + SIGPIPE, as for tools that SIGPIPE ends;
* memory exhausted (a run forced past its estimate): one line, exit status 2.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Callable

SIGPIPE_STATUS = 141


def guarded(main: Callable[[], int]) -> int:
    from . import signals as _signals

    try:
        status = main()
        sys.stdout.flush()  # a closed pipe shows here for buffered output
        return status
    except BrokenPipeError:
        _silence_stdout()
        return SIGPIPE_STATUS
    except KeyboardInterrupt as exc:  # SIGINT, and SIGTERM/SIGHUP as _signals.Terminated
        return _interrupted(exc)
    except MemoryError:
        _say("hybridloop: out of memory (the run was forced past its estimate, or the "
             "machine is busy); no run folder was written")
        return 2
    except Exception:
        interrupt = _signals.raised()
        if interrupt is None:
            raise
        # the signal's exception was caught and replaced on its way up (e.g. inside an import)
        return _interrupted(interrupt)


def _interrupted(exc: KeyboardInterrupt) -> int:
    from . import signals as _signals

    _say(f"hybridloop: interrupted by {_signals.describe(exc)}; no run folder was written")
    return _signals.exit_status(exc)


def _say(line: str) -> None:
    with contextlib.suppress(BrokenPipeError, OSError):
        print(line, file=sys.stderr, flush=True)


def _silence_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush raises nothing."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
