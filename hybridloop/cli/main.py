"""Muscle work loops from basis loops: run scenario files, analyse recordings, study orbits.

The commands: ``run``, ``validate``, ``list``, ``schema`` and ``bench`` here, and the plug-in
commands of ``PLUGIN_COMMANDS`` (``poincare``, ``analyze``, ``isometric``, ``continue``,
``sweep``). A thin ``cli(argv=None)``: parse, call the library, turn the project's errors into
one line on stderr and exit status 2 (no traceback).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

from .._version import __version__
from ..core.errors import HybridloopError
from .args import OneLineParser, positive_int

# Commands that live with the code they drive: module → must define HELP, add_arguments, main.
PLUGIN_COMMANDS = {"poincare": "hybridloop.cli.poincare", "analyze": "hybridloop.cli.analyze",
                   "isometric": "hybridloop.cli.isometric",
                   "continue": "hybridloop.cli.continuation", "sweep": "hybridloop.cli.sweep"}
BENCHMARKS = {"crossbridge": "hybridloop.cli.bench.crossbridge",
              "switched": "hybridloop.cli.bench.switched",
              "analyze": "hybridloop.cli.bench.analyze",
              "continuation": "hybridloop.cli.bench.continuation",
              "sweep": "hybridloop.cli.bench.sweep",
              "meanfield": "hybridloop.cli.bench.meanfield",
              "fit": "hybridloop.cli.bench.fit"}


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="hybridloop", description=__doc__.splitlines()[0],
                           epilog="Start with `hybridloop list`; every command has --help. "
                           "Guides: docs/index.md.")
    parser.add_argument("--version", action="version", version=f"hybridloop {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scenario file and write a run folder")
    run.add_argument("file", help="scenario file, or the name of a shipped scenario")
    run.add_argument("--out", help="run folder (default: runs/<scenario name>)")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                     help="override one key, e.g. --set model.n=50000 (value in TOML syntax)")
    run.add_argument("--quiet", action="store_true", help="no progress display")
    run.add_argument("--threads", type=positive_int, help="CPU threads for the Taichi kernels")
    run.add_argument("--overwrite", action="store_true",
                     help="replace an existing --out (only if it is a hybridloop run folder)")
    run.add_argument("--force", action="store_true",
                     help="run even beyond the resource limits (see validate --estimate)")
    run.add_argument("--scheduler", metavar="ADDRESS|FILE", help="flowchart analysis: run "
                     "its protocols as tasks on a running Dask cluster (tcp://host:8786 or a "
                     "scheduler file)")
    run.add_argument("--workers", type=positive_int, help="flowchart analysis: run its "
                     "protocols on N local Dask worker processes (127.0.0.1, stopped when "
                     "the run ends; Taichi threads per worker = cores / N or --threads)")

    val = sub.add_parser("validate", help="check scenario files against the schema")
    val.add_argument("files", nargs="+")
    val.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    val.add_argument("--estimate", action="store_true",
                     help="print the memory, work and time a run would need")
    val.add_argument("--force", action="store_true", help="accept runs beyond the resource "
                     "limits (the estimate is still printed with --estimate)")
    val.add_argument("--json", action="store_true", help="with --estimate: one JSON object "
                     "per file")

    sub.add_parser("list", help="shipped scenarios with their descriptions")
    schema = sub.add_parser("schema", help="every scenario key with its unit and default "
                            "(Markdown)")
    schema.add_argument("--readme", metavar="FILE",
                        help="rewrite the reference between the schema markers of FILE")

    bench = sub.add_parser("bench", help="measure kernel throughput against NumPy/SciPy")
    targets = bench.add_subparsers(dest="target", required=True)
    for name, module in BENCHMARKS.items():
        mod = importlib.import_module(module)
        mod.add_arguments(targets.add_parser(name, help=mod.HELP))
    for name, module in PLUGIN_COMMANDS.items():
        mod = importlib.import_module(module)
        mod.add_arguments(sub.add_parser(name, help=mod.HELP))
    return parser


def cli(argv: list[str] | None = None) -> int:
    from ..system import signals as _signals
    from ..system.unix import guarded

    _signals.install()
    return guarded(lambda: _cli(argv))


def _cli(argv: list[str] | None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return _dispatch(args)
    except HybridloopError as exc:
        print(f"hybridloop: {exc}", file=sys.stderr)
        return 2


def _dispatch(args: argparse.Namespace) -> int:
    if args.command == "run":
        return _run(args)
    if args.command == "validate":
        return _validate(args)
    if args.command == "list":
        return _list()
    if args.command == "schema":
        from ..scenario.reference import schema_markdown, update_readme

        if args.readme:
            update_readme(Path(args.readme))
        else:
            print(schema_markdown())
        return 0
    if args.command == "bench":
        return importlib.import_module(BENCHMARKS[args.target]).main(args)
    return importlib.import_module(PLUGIN_COMMANDS[args.command]).main(args)


def _run(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from ..core.progress import Progress
    from ..core.runtime import quiet_banner
    from ..scenario.shipped import load_named
    from ..workflows.runner import run_scenario

    if args.quiet:
        quiet_banner()
    scenario = load_named(args.file, args.overrides, force=args.force)
    if "sweep" in scenario.data:  # a sweep is many runs: refuse rather than run one silently
        raise HybridloopError(f"{args.file}: key 'sweep': this scenario is a sweep; run it "
                              f"with `hybridloop sweep {args.file}`")
    # the default runs/<name> is never replaced: the first free of <name>, <name>-2, ...
    out = Path(args.out) if args.out else Path("runs") / scenario.name
    progress = Progress(quiet=args.quiet)
    with _executor(args, scenario) as executor:  # a cluster is reached before any folder
        folder = run_scenario(scenario, out, progress=progress, threads=args.threads,
                              overwrite=args.overwrite, unique=not args.out,
                              executor=executor)
    progress.note(f"wrote {folder}")
    print(folder)  # the last line on stdout, also with --quiet: scripts read the -k suffix
    return 0


def _executor(args: argparse.Namespace, scenario):
    """Where the run's tasks go: here (``core.tasks.SERIAL``), or a Dask cluster."""
    import contextlib

    from ..core.tasks import SERIAL

    if not (args.scheduler or args.workers):
        return contextlib.nullcontext(SERIAL)
    from .args import check_cluster_options

    check_cluster_options(args, "tasks")
    option = "--scheduler" if args.scheduler else "--workers"
    kind = scenario["analysis"]["type"]
    if kind not in ("flowchart", "characterize", "fit"):
        raise HybridloopError(f"{option}: only analysis.type = 'flowchart', 'characterize' or "
                              "'fit' runs as tasks, "
                              f"this scenario's is {kind!r} (run it without {option}, or "
                              "sweep it with `hybridloop sweep`)")
    from ..sweep.cluster import open_executor

    return open_executor(args.workers, args.scheduler, args.threads)


def _validate(args: argparse.Namespace) -> int:
    from ..scenario.estimate import check_resources, estimate
    from ..scenario.preflight import check_data_files
    from ..scenario.shipped import load_named

    failed = 0
    for file in args.files:
        try:
            scenario = load_named(file, args.overrides, force=args.force or args.estimate)
            read = check_data_files(scenario)
            if args.estimate:
                _print_estimate(file, scenario, estimate(scenario), args.json)
                check_resources(scenario, force=args.force, shown=file)  # would run refuse it?
            else:
                print(f"{file}: ok" + (f" ({read} data files read)" if read else ""))
        except HybridloopError as exc:
            print(f"hybridloop: {exc}", file=sys.stderr)
            failed += 1
    return 2 if failed else 0


def _print_estimate(file: str, scenario, est, as_json: bool) -> None:
    """One line (or JSON object) per file; a sweep's says the total over its points and the
    time per point. A sweep's points run in worker processes that keep Taichi's kernels and
    the mean field's tables loaded, so that part of a run's fixed time is counted once
    (``cost_models.process_seconds``); start-up, figures and files are each point's."""
    import json

    points = _sweep_estimates(scenario) if "sweep" in scenario.data else None
    if as_json:
        out = {"file": file, **est.to_json()}
        if points:
            seconds = [p.seconds for p in points]
            total = _sweep_seconds(scenario, points)
            out["sweep"] = {"points": len(points), "seconds_total": total,
                            "seconds_per_point": total / len(points),
                            "seconds_per_point_max": max(seconds),
                            "memory_bytes_per_point_max": max(p.memory_bytes for p in points)}
        print(json.dumps(out))
    elif points:
        from ..scenario.estimate import _duration

        total = _sweep_seconds(scenario, points)
        print(f"{file}: sweep of {len(points)} points, about {_duration(total)} in all (the "
              "points one after another in one worker on this machine class, its kernel load "
              "once; more cores share it), "
              f"{_duration(total / len(points))} per point on average; one point: "
              f"{est.describe()} (at the reference throughput; see docs/reliability.md)")
    else:
        print(f"{file}: {est.describe()} (at the reference throughput; see "
              "docs/reliability.md)")


def _sweep_seconds(scenario, points: list) -> float:
    """The points' time one after another in one worker: every point's own run, and the
    once-per-process part of a run's fixed time (``process_seconds``) once."""
    from ..scenario.cost_models import process_seconds

    once = process_seconds(scenario.data)
    return sum(p.seconds for p in points) - (len(points) - 1) * once


def _sweep_estimates(scenario) -> list:
    """The estimate of every point of a sweep scenario (``sweep.plan``)."""
    from ..scenario.estimate import estimate
    from ..sweep.plan import plan_sweep

    plan = plan_sweep(scenario)
    return [estimate(plan.scenario(point)) for point in plan.points]


def _list() -> int:
    from ..scenario.shipped import shipped_scenarios

    for name, description in shipped_scenarios():
        print(f"{name:40s} {description}")
    return 0


def main() -> None:
    """The console script and ``python -m hybridloop``: ``cli`` and a quick exit (unlike
    ``cli``, which tests and scripts call in their own process, nothing runs after it)."""
    from ..system.shutdown import skip_final_collection

    status = cli()
    skip_final_collection()
    sys.exit(status)
