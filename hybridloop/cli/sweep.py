"""``hybridloop sweep FILE``: run a scenario's ``[sweep]`` points on Dask.

Exit status: 0 every point done; 1 the sweep finished with failed points (each recorded
with its one-line error); 2 bad input, found before any point runs; 128 + signal when
interrupted by SIGINT or SIGTERM (the finished points are kept: ``--resume`` goes on).
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from .args import check_cluster_options, positive_int

HELP = "run a scenario's [sweep] points on Dask (local cluster or --scheduler)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="scenario file with a [sweep] table (or --over axes), or "
                        "the name of a shipped scenario")
    parser.add_argument("--over", action="append", default=[], metavar="KEY=VALUES",
                        help="an axis: KEY=START:STOP:NUM or KEY=V1,V2,... (TOML values); "
                        "replaces the file's axis of that key, or adds one (fastest)")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override one key of every point")
    parser.add_argument("--workers", type=positive_int, help="local worker processes (default: one "
                        "per core; Taichi threads per worker = cores / workers)")
    parser.add_argument("--scheduler", metavar="ADDRESS|FILE",
                        help="use a running Dask cluster: tcp://host:8786 or a scheduler file")
    parser.add_argument("--threads", type=positive_int, help="Taichi threads per point "
                        "(default: the cores shared among the workers of each host)")
    parser.add_argument("--out", help="sweep folder (default: runs/<scenario name>)")
    parser.add_argument("--resume", action="store_true",
                        help="run only the points missing from --out")
    parser.add_argument("--quiet", action="store_true", help="no progress display")
    parser.add_argument("--dry-run", action="store_true",
                        help="validate and list the points; run nothing")


def main(args: argparse.Namespace) -> int:
    from ..scenario.load import load_scenario
    from ..scenario.shipped import find_scenario
    from ..sweep.engine import SweepInterrupted, run_sweep
    from ..sweep.plan import plan_sweep
    from ..sweep.progress import SweepProgress
    from ..system import signals as _signals
    from ..system.outdir import reserve_unique

    check_cluster_options(args, "points")
    plan = plan_sweep(load_scenario(find_scenario(args.file), args.overrides), args.over)
    if args.dry_run:
        for point in plan.points:
            print(f"{plan.folder(point)}  seed {point.seed}  {point.describe()}")
        return 0
    if args.out:
        out = Path(args.out)
    else:
        base = Path("runs") / plan.name
        out = base if args.resume else reserve_unique(base)
    progress = SweepProgress(len(plan.points), quiet=args.quiet)
    try:
        result = run_sweep(plan, out, workers=args.workers, scheduler=args.scheduler,
                           resume=args.resume, threads=args.threads, progress=progress,
                           command=_command(args))
    except (SweepInterrupted, KeyboardInterrupt) as exc:  # a signal during the outputs, too
        signum = exc.signum if isinstance(exc, SweepInterrupted) else _signals.signum(exc)
        print(f"hybridloop: sweep interrupted by {signal.Signals(signum).name}; finished "
              f"points kept in {out} (--resume goes on)", file=sys.stderr)
        return 128 + signum
    counts = result["counts"]
    if not args.quiet:
        print(f"sweep: {counts['done']} done, {counts['failed']} failed -> {out}",
              file=sys.stderr)
    print(out)  # the last line on stdout, also with --quiet (as `run` does)
    return 1 if counts["failed"] else 0


def _command(args: argparse.Namespace) -> dict:
    """The invocation, for the manifest."""
    keys = ("file", "over", "overrides", "workers", "scheduler", "threads", "out", "resume")
    return {k: getattr(args, k) for k in keys}
