"""The scenario runner: one run folder per scenario, written to a temporary sibling first."""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import _argcheck
from ._catalog import resolve, sections
from ._errors import HybridloopError
from ._progress import QUIET, Progress
from ._scenario import Scenario
from ._trace import Trace
from ._version import __version__


@dataclass
class RunContext:
    """What a workflow writes through: traces, runs, comparisons, figures and metrics.

    Paths recorded in the summary are relative to the run folder.
    """

    folder: Path
    scenario: Scenario
    progress: Progress = QUIET
    threads: int | None = None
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

    def compare(self, name: str, pearson_r: float, net_work_reference: float,
                net_work_predicted: float, **extra: Any) -> None:
        self.comparisons.append({"name": name, "pearson_r": pearson_r,
                                 "net_work_reference": net_work_reference,
                                 "net_work_predicted": net_work_predicted, **extra})

    def save_figure(self, name: str, fig) -> str:
        """Save a matplotlib figure as ``figures/<name>.png`` and close it."""
        import matplotlib.pyplot as plt

        rel = f"figures/{name}.png"
        (self.folder / "figures").mkdir(exist_ok=True)
        fig.savefig(self.folder / rel, dpi=130, bbox_inches="tight")
        plt.close(fig)
        self.figures.append(rel)
        return rel


def run_scenario(scenario: Scenario, out: str | Path, *, progress: Progress = QUIET,
                 threads: int | None = None, overwrite: bool = False,
                 unique: bool = False) -> Path:
    """Run the scenario's analysis and leave a complete run folder at ``out``.

    The folder is reserved atomically and built under a temporary sibling that is renamed
    onto it when complete, so a failed or interrupted run leaves nothing (``_outdir``).
    ``unique`` takes the first free of ``out``, ``out-2``, ...; otherwise an existing ``out``
    is an error unless ``overwrite`` and it is a run folder. It holds ``scenario.toml``
    (resolved), ``summary.json``, ``traces/*.csv`` and ``figures/*.png``. Returns the folder.
    """
    from . import _signals
    from ._outdir import reserve
    from ._taichi import prefer, scenario_arch

    _argcheck.scenario(scenario)
    if threads is not None:
        threads = _argcheck.count(threads, "threads")
    arch = scenario_arch(scenario)
    with _signals.deferred():  # a signal now would leave the reservation half made
        slot = reserve(Path(out), unique=unique, overwrite=overwrite)
    try:
        prefer(arch=arch, threads=threads)
        tmp = slot.tmp
        ctx = RunContext(tmp, scenario, progress=progress, threads=threads)
        started = time.perf_counter()
        workflow = resolve(sections()["analysis"].variants[scenario["analysis"]["type"]].factory)
        workflow(scenario, ctx)
        elapsed = time.perf_counter() - started
        (tmp / "scenario.toml").write_text(scenario.to_toml())
        (tmp / "summary.json").write_text(_summary_json(ctx, elapsed))
        with _signals.deferred():
            return slot.commit()
    except BaseException:
        with _signals.deferred():
            slot.abandon()
        raise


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
    from ._taichi import taichi_backend, taichi_config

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
    }


def _json_default(value: Any) -> Any:
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} to JSON")
