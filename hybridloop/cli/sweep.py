"""``hybridloop sweep FILE``: run a scenario's ``[sweep]`` points on Dask.

Exit status: 0 every point done; 1 the sweep finished with failed points (each recorded
with its one-line error); 2 bad input, found before any point runs; 128 + signal when
interrupted by SIGINT or SIGTERM (the finished points are kept: ``--resume`` goes on).
"""

from __future__ import annotations

import argparse
import math
import shutil
import signal
import sys
from pathlib import Path

from ..core.errors import HybridloopError
from .args import check_cluster_options, positive_int

HELP = "run a scenario's [sweep] points on Dask (local cluster or --scheduler)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="scenario file with a [sweep] table (or --over axes), or "
                        "the name of a shipped scenario")
    parser.add_argument("--over", action="append", default=[], metavar="KEY=VALUES",
                        help="an axis: KEY=START:STOP:NUM or KEY=V1,V2,... (TOML values; "
                        "KEY=MIN,MAX in a sampled sweep, mode lhs or sobol); replaces the "
                        "file's axis of that key, or adds one (fastest)")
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
    from ..scenario.shipped import load_named
    from ..sweep.engine import SweepInterrupted, run_sweep
    from ..sweep.plan import plan_sweep
    from ..sweep.progress import SweepProgress
    from ..system import signals as _signals
    from ..system.outdir import check_out_path, reserve_unique

    check_cluster_options(args, "points")
    scenario = load_named(args.file, args.overrides)
    for item in args.over:
        _check_over(item, scenario.data)
    plan = plan_sweep(scenario, args.over)
    if args.dry_run:
        for point in plan.points:
            print(f"{plan.folder(point)}  seed {point.seed}  {point.describe()}")
        return 0
    out = Path(args.out) if args.out else Path("runs") / plan.name
    check_out_path(out)
    if out.exists() and not out.is_dir():
        raise HybridloopError(f"{out}: is a file, not a sweep folder (choose another --out)")
    if args.resume and not (out / "sweep.json").is_file():
        raise HybridloopError(f"--resume: {out} holds no sweep (no sweep.json); run without "
                              "--resume to start one")
    fresh = not out.exists()
    made = [p for p in [out.parent, *out.parent.parents] if not p.exists()]
    if fresh or not args.out and not args.resume:
        _make_parent(out)
        out = out if args.out else reserve_unique(out)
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
    except HybridloopError:  # SweepInterrupted is one too: it is handled above
        if fresh or not args.out and not args.resume:
            _remove_if_no_point(out, made)  # e.g. a cluster that would not start
        raise
    counts = result["counts"]
    if not args.quiet:
        print(f"sweep: {counts['done']} done, {counts['failed']} failed -> {out}",
              file=sys.stderr)
        for rel in result["figures"]:  # as `run` lists its figures
            print(f"figure: {out / rel}")
    print(out)  # the last line on stdout, also with --quiet (as `run` does)
    return 1 if counts["failed"] else 0


def _check_over(item: str, data: dict) -> None:
    """Refuse an ``--over`` whose text is neither a range nor values of the key's kind:
    ``0:90`` or ``a:b:3`` would otherwise become strings, which fail later in a ``[sweep.set]``
    expression that never names what was typed."""
    from ..core.errors import ScenarioError
    from ..sweep.spec import parse_over

    key, _, text = item.partition("=")
    if ":" in text and "," not in text and not text.strip().startswith(("'", '"')):
        parts = text.split(":")
        ok = len(parts) == 3 and all(_is_finite(p) for p in parts[:2]) and parts[2].strip(
            ).isdigit() and int(parts[2]) >= 1
        if not ok:
            raise ScenarioError(f"--over {item!r}: expected KEY=START:STOP:NUM with finite "
                                "numbers START and STOP and an integer NUM >= 1")
    key, values = parse_over(item)
    current: object = data
    for part in key.split("."):
        current = current.get(part) if isinstance(current, dict) else None
    if current is None or isinstance(current, str):
        return  # a new axis name, an unset key or a string key: the points' checks name it
    for value in values:
        if isinstance(value, str):
            raise ScenarioError(f"--over {item!r}: {value!r} is not a TOML value like the "
                                f"scenario's {key} = {current!r} (strings need quotes)")


def _is_finite(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


def _make_parent(out: Path) -> None:
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise HybridloopError(f"{out.parent}: cannot create the folder ({exc.strerror})"
                              ) from None


def _remove_if_no_point(out: Path, parents: list[Path]) -> None:
    """Remove a sweep folder made by this command, and the ``parents`` it made, when no
    point of it finished: a failed start writes nothing."""
    if out.is_dir() and not any(out.glob("points/*/summary.json")):
        shutil.rmtree(out, ignore_errors=True)
        for parent in parents:  # innermost first
            try:
                parent.rmdir()
            except OSError:
                break


def _command(args: argparse.Namespace) -> dict:
    """The invocation, for the manifest."""
    keys = ("file", "over", "overrides", "workers", "scheduler", "threads", "out", "resume")
    return {k: getattr(args, k) for k in keys}
