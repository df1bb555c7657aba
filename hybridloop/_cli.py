"""Command line: ``hybridloop run|validate|list|schema|bench|poincare|analyze``.

A thin ``cli(argv=None)``: parse, call the library, turn the project's errors into one
line on stderr and exit status 2 (no traceback).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
from pathlib import Path

from ._errors import HybridloopError
from ._version import __version__

# Commands that live with the code they drive: module → must define HELP, add_arguments, main.
PLUGIN_COMMANDS = {"poincare": "hybridloop._cli_poincare", "analyze": "hybridloop._cli_analyze"}
BENCHMARKS = {"crossbridge": "hybridloop._bench_crossbridge",
              "switched": "hybridloop._bench_switched",
              "meanfield": "hybridloop._bench_meanfield"}


def _available(table: dict[str, str]) -> dict[str, str]:
    return {k: m for k, m in table.items() if importlib.util.find_spec(m) is not None}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hybridloop", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"hybridloop {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scenario file and write a run folder")
    run.add_argument("file", help="scenario file, or the name of a shipped scenario")
    run.add_argument("--out", help="run folder (default: runs/<scenario name>)")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                     help="override one key, e.g. --set model.n=50000 (value in TOML syntax)")
    run.add_argument("--quiet", action="store_true", help="no progress display")
    run.add_argument("--threads", type=int, help="CPU threads for the Taichi kernels")
    run.add_argument("--overwrite", action="store_true", help="replace an existing --out")

    val = sub.add_parser("validate", help="check scenario files against the schema")
    val.add_argument("files", nargs="+")
    val.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")

    sub.add_parser("list", help="shipped scenarios with their descriptions")
    schema = sub.add_parser("schema", help="every scenario key with its unit and default "
                            "(Markdown)")
    schema.add_argument("--readme", metavar="FILE",
                        help="rewrite the reference between the schema markers of FILE")

    bench = sub.add_parser("bench", help="measure kernel throughput against NumPy/SciPy")
    targets = bench.add_subparsers(dest="target", required=True)
    for name, module in _available(BENCHMARKS).items():
        mod = importlib.import_module(module)
        mod.add_arguments(targets.add_parser(name, help=mod.HELP))
    for name, module in _available(PLUGIN_COMMANDS).items():
        mod = importlib.import_module(module)
        mod.add_arguments(sub.add_parser(name, help=mod.HELP))
    return parser


def cli(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return _dispatch(args)
    except HybridloopError as exc:
        print(f"hybridloop: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hybridloop: interrupted; no run folder was written", file=sys.stderr)
        return 130


def _dispatch(args: argparse.Namespace) -> int:
    if args.command == "run":
        return _run(args)
    if args.command == "validate":
        return _validate(args)
    if args.command == "list":
        return _list()
    if args.command == "schema":
        from ._docs import schema_markdown, update_readme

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
    from ._progress import Progress
    from ._runner import run_scenario
    from ._scenario import load_scenario
    from ._shipped import find_scenario

    scenario = load_scenario(find_scenario(args.file), args.overrides)
    out = Path(args.out) if args.out else _fresh_folder(Path("runs") / scenario.name)
    progress = Progress(quiet=args.quiet)
    folder = run_scenario(scenario, out, progress=progress, threads=args.threads,
                          overwrite=args.overwrite)
    progress.note(f"wrote {folder}")
    if args.quiet:
        return 0
    print(folder)
    return 0


def _fresh_folder(base: Path) -> Path:
    """``runs/<name>``, or ``runs/<name>-2``, ... so a default run never replaces another."""
    candidate, k = base, 1
    while candidate.exists():
        k += 1
        candidate = base.with_name(f"{base.name}-{k}")
    return candidate


def _validate(args: argparse.Namespace) -> int:
    from ._scenario import load_scenario

    failed = 0
    for file in args.files:
        try:
            load_scenario(file, args.overrides)
            print(f"{file}: ok")
        except HybridloopError as exc:
            print(f"hybridloop: {exc}", file=sys.stderr)
            failed += 1
    return 2 if failed else 0


def _list() -> int:
    from ._shipped import shipped_scenarios

    for name, description in shipped_scenarios():
        print(f"{name:40s} {description}")
    return 0


def main() -> None:
    sys.exit(cli())
