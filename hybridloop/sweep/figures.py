"""Figures of a sweep from its tidy rows: one figure per metric.

One axis: the metric against the axis with ±1 SEM error bars. Two axes: a heat map (x = first
axis, y = second) with the optimum starred. More: the two fastest axes as heat maps, one
panel per combination of the slower ones. Net work and r are best at their largest value,
the work ratio (predicted / work loop) closest to 1. The metrics are the flow chart's
comparison of the predicted loop with the work loop (r, work ratio, the work loop's net
work) where the workflow compares, else the run's net work.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..figures import axes as figs
from ..system.atomic import replaced
from .plan import SweepPlan, axis_number
from .spec import Axis

# (column, SEM column, label, best: "max" or "one")
COMPARED = (("pearson_r", "pearson_r_sem", "r (predicted vs work loop)", "max"),
            ("work_ratio", "work_ratio_sem", "work ratio W_predicted / W_work loop", "one"),
            ("net_work_reference", "net_work_reference_sem", "net work of the work loop W",
             "max"))
RUN = (("net_work", "net_work_sem", "net work W", "max"),)


def select(rows: list[dict]) -> tuple[list[dict], tuple, str]:
    """The rows to map (one per point and group), their metrics and a title note."""
    compared = [r for r in rows if r.get("record") == "comparison"]
    if compared:
        candidates = [r.get("candidate") for r in compared]
        pick = "predicted" if "predicted" in candidates else candidates[0]
        return [r for r in compared if r.get("candidate") == pick], COMPARED, f"{pick}"
    metrics = [r for r in rows if r.get("record") == "metrics" and r.get("net_work") is not None]
    return metrics, RUN, ""


def sweep_figures(out: Path, plan: SweepPlan, rows: list[dict]) -> list[str]:
    """Write ``figures/sweep_<metric>[_T<period>].png``; returns their paths (relative)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    chosen, metrics, note = select(rows)
    if not chosen:
        return []
    axes = plan.axes[:1] if plan.mode == "zip" else plan.axes
    groups = _groups(chosen)
    written = []
    (out / "figures").mkdir(exist_ok=True)
    for group, group_rows in groups.items():
        for column, sem, label, best in metrics:
            if not any(r.get(column) is not None for r in group_rows):
                continue
            fig = _figure(plan, axes, group_rows, column, sem, label, best)
            suffix = f"_T{group:g}" if group is not None else ""
            title = f"{plan.name}: {label}" + (f", {note}" if note else "")
            fig.suptitle(title + (f", T = {group:g}" if group is not None else ""), fontsize=9)
            rel = f"figures/sweep_{column}{suffix}.png"
            try:
                with replaced(out / rel) as tmp:  # a map is never seen half-written
                    fig.savefig(tmp, dpi=130, bbox_inches="tight", format="png")
            finally:
                plt.close(fig)
            written.append(rel)
    return written


def _groups(rows: list[dict]) -> dict[Any, list[dict]]:
    """Rows of one point that differ by period (several periods per point) map separately."""
    per_point: dict[int, int] = {}
    for r in rows:
        per_point[r["point"]] = per_point.get(r["point"], 0) + 1
    if max(per_point.values()) == 1 or not all("period" in r for r in rows):
        return {None: rows}
    out: dict[Any, list[dict]] = {}
    for r in rows:
        out.setdefault(r["period"], []).append(r)
    return out


def _figure(plan, axes: list[Axis], rows, column, sem, label, best):
    by_point = {r["point"]: r for r in rows}
    values = {p.index: p.values for p in plan.points}
    if len(axes) == 1:
        fig, ax = figs.subplots(1, 1, size=4.0)
        _line(ax[0, 0], axes[0], by_point, values, column, sem, label, best)
        return fig
    slow = axes[:-2]
    combos = list(itertools.product(*(a.values for a in slow))) or [()]
    ncols = min(4, len(combos))
    nrows = math.ceil(len(combos) / ncols)
    fig, grid = figs.subplots(nrows, ncols, size=3.4)
    data = [_cells(axes, combo, slow, by_point, values, column) for combo in combos]
    finite = np.concatenate([d[np.isfinite(d)] for d in data]) if data else np.array([])
    norm, cmap = _norm(finite, best)
    for k, (combo, cells) in enumerate(zip(combos, data, strict=True)):
        ax = grid[k // ncols, k % ncols]
        title = ", ".join(f"{a.key} = {_label(v)}" for a, v in zip(slow, combo, strict=True))
        image = _heat(ax, axes[-2], axes[-1], cells, norm, cmap, best)
        ax.set_title(title, fontsize=8)
    for k in range(len(combos), nrows * ncols):
        grid[k // ncols, k % ncols].set_visible(False)
    fig.colorbar(image, ax=grid.ravel().tolist(), shrink=0.8, label=label)
    return fig


def _cells(axes, combo, slow, by_point, values, column) -> np.ndarray:
    x_axis, y_axis = axes[-2], axes[-1]
    cells = np.full((len(y_axis.values), len(x_axis.values)), np.nan)
    for index, vals in values.items():
        if any(vals[a.key] != v for a, v in zip(slow, combo, strict=True)):
            continue
        row = by_point.get(index)
        if row is None or row.get(column) is None:
            continue
        i = y_axis.values.index(vals[y_axis.key])
        j = x_axis.values.index(vals[x_axis.key])
        cells[i, j] = float(row[column])
    return cells


def _norm(finite: np.ndarray, best: str):
    from matplotlib.colors import Normalize, TwoSlopeNorm

    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    if best == "one" and lo < 1.0 < hi:
        return TwoSlopeNorm(1.0, lo, hi), "RdBu_r"
    return Normalize(lo, hi if hi > lo else lo + 1e-12), "viridis"


def _heat(ax, x_axis: Axis, y_axis: Axis, cells, norm, cmap, best):
    image = ax.imshow(cells, origin="lower", aspect="auto", norm=norm, cmap=cmap)
    ax.set_xticks(range(len(x_axis.values)), [_label(v) for v in x_axis.values], fontsize=7)
    ax.set_yticks(range(len(y_axis.values)), [_label(v) for v in y_axis.values], fontsize=7)
    ax.set_xlabel(x_axis.key)
    ax.set_ylabel(y_axis.key)
    if cells.size <= 120:
        for (i, j), v in np.ndenumerate(cells):
            if np.isfinite(v):
                ax.text(j, i, f"{v:.2g}", ha="center", va="center", fontsize=6, color="w"
                        if norm(v) < 0.35 or norm(v) > 0.85 else "k")
    k = optimum(cells.ravel(), best)
    if k is not None:
        i, j = np.unravel_index(k, cells.shape)
        ax.plot(j, i, marker="*", ms=14, mfc="gold", mec="k", label="optimum")
        ax.legend(fontsize=6, loc="upper right")
    return image


def _line(ax, axis: Axis, by_point, values, column, sem, label, best) -> None:
    xs, ys, es = [], [], []
    for index, vals in values.items():
        row = by_point.get(index)
        if row is None or row.get(column) is None:
            continue
        x = axis_number(vals[axis.key])
        xs.append(x if x is not None else axis.values.index(vals[axis.key]))
        ys.append(float(row[column]))
        es.append(float(row[sem]) if row.get(sem) not in (None, "") else 0.0)
    ax.errorbar(xs, ys, yerr=es, marker="o", ms=4, capsize=2, lw=1.0, color="k")
    k = optimum(np.array(ys), best)
    if k is not None:
        ax.plot(xs[k], ys[k], marker="*", ms=14, mfc="gold", mec="k", ls="",
                label=f"optimum: {axis.key} = {_label(values_at(axis, xs[k]))}")
        ax.legend(fontsize=7)
    if all(axis_number(v) is None for v in axis.values):
        ax.set_xticks(range(len(axis.values)), [_label(v) for v in axis.values])
    ax.set_xlabel(axis.key)
    ax.set_ylabel(label)


def values_at(axis: Axis, x: float) -> Any:
    for v in axis.values:
        if axis_number(v) == x:
            return v
    return axis.values[int(x)] if float(x).is_integer() and int(x) < len(axis.values) else x


def optimum(values: np.ndarray, best: str) -> int | None:
    """Index of the best finite value: the largest, or the closest to 1 (work ratio)."""
    values = np.asarray(values, dtype=float)
    if not np.isfinite(values).any():
        return None
    score = values if best == "max" else -np.abs(values - 1.0)
    return int(np.nanargmax(np.where(np.isfinite(values), score, np.nan)))


def _label(value: Any) -> str:
    x = axis_number(value)
    return f"{x:g}" if x is not None else str(value)
