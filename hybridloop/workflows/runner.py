"""The scenario runner: one run folder per scenario, written to a temporary sibling first."""

from __future__ import annotations

import csv
import json
import os
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._version import __version__
from ..core import argcheck as _argcheck
from ..core.errors import HybridloopError
from ..core.progress import QUIET, Progress
from ..core.tasks import SERIAL, Executor
from ..core.trace import Trace
from ..figures.axes import SAVE_DPI
from ..scenario.catalog import resolve, sections
from ..scenario.load import Scenario


@dataclass
class RunContext:
    """What a workflow writes through: traces, runs, comparisons, figures and metrics.

    Paths recorded in the summary are relative to the run folder.
    """

    folder: Path
    scenario: Scenario
    progress: Progress = QUIET
    threads: int | None = None
    executor: Executor = SERIAL  # where independent pieces run (core.tasks)
    runs: list[dict[str, Any]] = field(default_factory=list)
    comparisons: list[dict[str, Any]] = field(default_factory=list)
    figures: list[str] = field(default_factory=list)
    metrics: dict[str, Any] = field(default_factory=dict)

    def write_trace(self, name: str, trace: Trace, net_work: float | None = None,
                    **extra: Any) -> str:
        """Write ``traces/<name>.csv`` and record it as a run."""
        rel = f"traces/{name}.csv"
        (self.folder / "traces").mkdir(exist_ok=True)
        trace.to_csv(self.folder / rel)
        self.runs.append({"name": name, "csv": rel, "net_work": net_work, **extra})
        return rel

    def write_table(self, rel: str, header: Sequence[str], rows: Iterable[Sequence[Any]], *,
                    line_end: str = "\r\n") -> str:
        """Write a CSV table at ``rel`` (e.g. ``tables/x.csv``) from already formatted rows.

        ``line_end`` is the csv module's default (RFC 4180) unless a table has always been
        written with plain newlines (the work maps): output files do not change.
        """
        path = self.folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "w", newline="") as fh:
            writer = csv.writer(fh, lineterminator=line_end)
            writer.writerow(header)
            writer.writerows(rows)
        return rel

    def write_text(self, rel: str, text: str) -> str:
        """Write a text file at ``rel`` (e.g. a scenario a workflow hands on)."""
        path = self.folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        return rel

    def compare(self, name: str, pearson_r: float, net_work_reference: float,
                net_work_predicted: float, **extra: Any) -> None:
        self.comparisons.append({"name": name, "pearson_r": pearson_r,
                                 "net_work_reference": net_work_reference,
                                 "net_work_predicted": net_work_predicted, **extra})

    def save_figure(self, name: str, fig) -> str:
        """Save a matplotlib figure as ``figures/<name>.png`` and close it (tight bounding
        box: cropped, never rescaled, so text keeps its size in points)."""
        import matplotlib.pyplot as plt

        rel = f"figures/{name}.png"
        (self.folder / "figures").mkdir(exist_ok=True)
        fig.savefig(self.folder / rel, dpi=SAVE_DPI, bbox_inches="tight")
        plt.close(fig)
        self.figures.append(rel)
        return rel


def run_scenario(scenario: Scenario, out: str | Path, *, progress: Progress = QUIET,
                 threads: int | None = None, overwrite: bool = False,
                 unique: bool = False, executor: Executor = SERIAL) -> Path:
    """Run the scenario's analysis and leave a complete run folder at ``out``.

    The folder is reserved atomically and built under a temporary sibling that is renamed
    onto it when complete, so a failed or interrupted run leaves nothing (``system.outdir``).
    ``unique`` takes the first free of ``out``, ``out-2``, ...; otherwise an existing ``out``
    is an error unless ``overwrite`` and it is a run folder. It holds ``scenario.toml``
    (resolved), ``summary.json``, ``traces/*.csv`` and ``figures/*.png``. Returns the folder.
    ``executor`` (``core.tasks``) runs the independent pieces of workflows that have them
    (the flow chart's protocols); the results do not depend on it. Unless ``progress`` is
    quiet, the figures' paths are printed on standard output once the folder is in place.
    """
    from ..core.runtime import prefer, scenario_arch
    from ..system import signals as _signals
    from ..system.outdir import reserve

    _check_scenario(scenario)
    if threads is not None:
        threads = _argcheck.count(threads, "threads")
    arch = scenario_arch(scenario)
    with _signals.deferred():  # a signal now would leave the reservation half made
        slot = reserve(Path(out), unique=unique, overwrite=overwrite)
    try:
        prefer(arch=arch, threads=threads)
        tmp = slot.tmp
        ctx = RunContext(tmp, scenario, progress=progress, threads=threads, executor=executor)
        started = time.perf_counter()
        workflow = resolve(sections()["analysis"].variants[scenario["analysis"]["type"]].factory)
        workflow(scenario, ctx)
        elapsed = time.perf_counter() - started
        (tmp / "scenario.toml").write_text(scenario.to_toml())
        (tmp / "summary.json").write_text(_summary_json(ctx, elapsed))
        with _signals.deferred():
            folder = slot.commit()
    except BaseException:
        with _signals.deferred():
            slot.abandon()
        raise
    list_figures(folder, ctx.figures, progress)
    return folder


def list_figures(folder: Path, figures: Sequence[str], progress: Progress = QUIET) -> None:
    """Print each figure's path (``figure: <folder>/figures/<name>.png``) on standard output,
    unless ``progress`` is quiet. The run folder's path is printed after these by the CLI,
    as the last line."""
    if progress.quiet:
        return
    for rel in figures:
        print(f"figure: {Path(folder) / rel}", flush=True)


def _summary_json(ctx: RunContext, elapsed: float) -> str:
    try:
        text = json.dumps(_summary(ctx, elapsed), indent=2, default=_json_default,
                          allow_nan=False)
    except ValueError:
        bad = [k for k, v in ctx.metrics.items() if isinstance(v, float) and v != v]
        raise HybridloopError(f"the run produced non-finite results (e.g. metrics {bad}); "
                              "no run folder was written") from None
    return text + "\n"


def _summary(ctx: RunContext, elapsed: float) -> dict[str, Any]:
    from ..core.runtime import taichi_backend, taichi_config

    config = taichi_config()
    return {
        "scenario": ctx.scenario.name,
        "version": __version__,
        "seed": ctx.scenario.seed,
        "threads": (config.threads or os.cpu_count()) if config else None,
        "arch": config.arch if config else None,
        "backend": taichi_backend(),  # what ran: "cpu" if a requested GPU was absent
        "runs": ctx.runs,
        "comparisons": ctx.comparisons,
        "figures": ctx.figures,
        "metrics": ctx.metrics,
        "timing": {"seconds": round(elapsed, 3)},
        **({} if ctx.executor.in_process else {"executor": ctx.executor.describe()}),
    }


def _json_default(value: Any) -> Any:
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} to JSON")


def _check_scenario(value: Any) -> Scenario:
    """``run_scenario``'s first argument: a ``Scenario`` (from ``load_scenario``)."""
    if not isinstance(value, Scenario):
        hint = " (load it with load_scenario(path) or validate(dict))" if isinstance(
            value, dict | str) else ""
        raise TypeError(f"scenario must be a Scenario, got {type(value).__name__}{hint}")
    return value
