"""Figures of a sweep from its tidy rows: one figure per metric.

One axis: the metric against the axis with ±1 SEM error bars. Two axes: a heat map (x = first
axis, y = second) with the optimum outlined. More: the two fastest axes as heat maps, one
panel per combination of the slower ones. A sampled sweep (Latin hypercube, Sobol') has no
grid: its points are scattered, coloured by the metric, one panel per pair of axes (log axes
where the axis was sampled on a log scale), the optimum ringed. Net work and r are best at
their largest value, the work ratio (predicted / work loop) closest to 1. The metrics are
the flow chart's comparison of the predicted loop with the work loop (r, work ratio, the
work loop's net work) where the workflow compares, else the run's net work. Net work is
coloured as everywhere in the project: green positive, red negative, on a map centred at 0;
the work ratio on a map centred at 1. Axes carry the keys' units from the schema.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np

from ..figures import axes as figs
from ..scenario.units import key_unit
from ..system.atomic import replaced
from .plan import SweepPlan, axis_number
from .spec import Axis, expression_names

# (column, SEM column, label, best: "max" or "one"); "{work}" is the model's work unit
COMPARED = (("pearson_r", "pearson_r_sem", "r, predicted vs work loop (dimensionless)", "max"),
            ("work_ratio", "work_ratio_sem",
             "work ratio W_predicted / W_work loop (dimensionless)", "one"),
            ("net_work_reference", "net_work_reference_sem",
             "net work of the work loop W ({work})", "max"))
RUN = (("net_work", "net_work_sem", "net work W ({work})", "max"),)
LABEL_PT = figs.SMALL  # cell labels: at least the smallest text of every figure


def work_unit(plan: SweepPlan) -> str:
    """Work per cycle in the model's units (the crossbridge's are named)."""
    model = plan.scenario(plan.points[0])["model"]["type"] if plan.points else ""
    return figs.XB_WORK if str(model).startswith("crossbridge") else "model force × length"


def axis_label(plan: SweepPlan, axis: Axis) -> str:
    """``key (unit)``: a sweep variable takes the unit of the key its expression sets."""
    scenario = plan.scenario(plan.points[0]) if plan.points else {}
    unit = key_unit(scenario, axis.key)
    if not unit and axis.is_variable:
        for key, expr in plan.derived.items():
            if axis.key in expression_names(expr) and key_unit(scenario, key):
                return f"{axis.key} ({key_unit(scenario, key)}, as {key})"
    return f"{axis.key} ({unit or 'no unit'})"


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
    work = work_unit(plan)
    for group, group_rows in groups.items():
        for column, sem, label, best in metrics:
            if not any(r.get(column) is not None for r in group_rows):
                continue
            label = label.format(work=work)
            fig = _figure(plan, axes, group_rows, column, sem, label, best)
            suffix = f"_T{group:g}" if group is not None else ""
            title = f"{plan.name}: {label.split(' (')[0]}" + (
                f" ({note} loop)" if note and column != "net_work_reference" else "")
            fig.suptitle(title + (f", T = {group:g}" if group is not None else ""), fontsize=10)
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
        fig, ax = figs.subplots(1, 1, size=4.4)
        _line(ax[0, 0], axes[0], by_point, values, column, sem, label, best,
              axis_label(plan, axes[0]), ordered=plan.sampled)
        if axes[0].scale == "log":
            ax[0, 0].set_xscale("log")
        return fig
    if plan.sampled:
        return _scatter(plan, axes, by_point, column, label, best)
    slow = axes[:-2]
    combos = list(itertools.product(*(a.values for a in slow))) or [()]
    nrows, ncols = figs.grid_shape(len(combos))
    fig, grid = figs.subplots(nrows, ncols, size=_cell_size(axes[-2], axes[-1]))
    data = [_cells(axes, combo, slow, by_point, values, column) for combo in combos]
    finite = np.concatenate([d[np.isfinite(d)] for d in data]) if data else np.array([])
    norm, cmap = _norm(finite, best, column)
    labels = (axis_label(plan, axes[-2]), axis_label(plan, axes[-1]))
    scenario = plan.scenario(plan.points[0]) if plan.points else {}
    units = {a.key: key_unit(scenario, a.key) for a in slow}
    for k, (combo, cells) in enumerate(zip(combos, data, strict=True)):
        ax = grid[k // ncols, k % ncols]
        title = ", ".join(f"{a.key} = {_label(v)} {units[a.key]}".strip()
                          for a, v in zip(slow, combo, strict=True))
        image = _heat(ax, axes[-2], axes[-1], cells, norm, cmap, best, labels)
        ax.set_title("\n".join(t for t in (title, ax.get_title()) if t), fontsize=figs.TITLE)
    figs.hide_unused(grid, len(combos))
    fig.colorbar(image, ax=grid.ravel().tolist(), shrink=0.8, label=label)
    _fit_cell_labels(fig)
    return fig


def _cell_size(x_axis: Axis, y_axis: Axis) -> float:
    """Panel inches: wide enough that a cell holds its label at ``LABEL_PT``."""
    return float(np.clip(0.7 * max(len(x_axis.values), len(y_axis.values)), 3.6, 8.0))


def _fit_cell_labels(fig) -> None:
    """Cell labels wider or taller than their cell would spill into the neighbours: a
    panel whose labels do not all fit shows none (the colour bar still reads the value)."""
    renderer = figs.laid_out(fig)
    for ax in fig.axes:
        cells = [t for t in ax.texts if t.get_gid() == "cell"]
        if not cells:
            continue
        nx = len(ax.get_xticks())
        ny = len(ax.get_yticks())
        box = ax.get_window_extent(renderer)
        w, h = box.width / max(nx, 1), box.height / max(ny, 1)
        if any(t.get_window_extent(renderer).width > 0.92 * w
               or t.get_window_extent(renderer).height > 0.92 * h for t in cells):
            for t in cells:
                t.remove()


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


def _norm(finite: np.ndarray, best: str, column: str):
    """Net work: green positive, red negative, centred at 0. The work ratio: centred at 1.
    Others (r): a sequential map over their range."""
    from matplotlib.colors import CenteredNorm, Normalize

    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    if column.startswith("net_work"):
        return CenteredNorm(0.0, max(abs(lo), abs(hi)) or 1e-12), figs.WORK_CMAP
    if best == "one":
        return CenteredNorm(1.0, max(abs(lo - 1.0), abs(hi - 1.0)) or 1e-12), "RdBu_r"
    return Normalize(lo, hi if hi > lo else lo + 1e-12), "viridis"


def _heat(ax, x_axis: Axis, y_axis: Axis, cells, norm, cmap, best, labels):
    from matplotlib.patches import Rectangle

    image = ax.imshow(cells, origin="lower", aspect="auto", norm=norm, cmap=cmap)
    ax.set_xticks(range(len(x_axis.values)), [_label(v) for v in x_axis.values],
                  fontsize=figs.SMALL)
    ax.set_yticks(range(len(y_axis.values)), [_label(v) for v in y_axis.values],
                  fontsize=figs.SMALL)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    if cells.size <= 120:
        for (i, j), v in np.ndenumerate(cells):
            if np.isfinite(v):
                shade = norm(v)
                ax.text(j, i, f"{v:.2g}", ha="center", va="center", fontsize=LABEL_PT,
                        gid="cell", color="w" if shade < 0.2 or shade > 0.8 else "k")
    k = optimum(cells.ravel(), best)
    if k is not None:  # outlined, so that its value stays readable
        i, j = np.unravel_index(k, cells.shape)
        ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1.0, 1.0, fill=False, ec="k", lw=2.2,
                               zorder=3))
        ax.set_title(f"best (outlined): {cells[i, j]:.3g} at {x_axis.key} = "
                     f"{_label(x_axis.values[j])}, {y_axis.key} = {_label(y_axis.values[i])}",
                     fontsize=figs.SMALL)
    return image


def _line(ax, axis: Axis, by_point, values, column, sem, label, best, xlabel,
          ordered: bool = False) -> None:
    """The metric against one axis; ``ordered``: the points sorted along it (a sampled
    axis holds its values in the design's order)."""
    xs, ys, es = [], [], []
    for index, vals in values.items():
        row = by_point.get(index)
        if row is None or row.get(column) is None:
            continue
        x = axis_number(vals[axis.key])
        xs.append(x if x is not None else axis.values.index(vals[axis.key]))
        ys.append(float(row[column]))
        es.append(float(row[sem]) if row.get(sem) not in (None, "") else 0.0)
    if ordered:
        order = np.argsort(xs, kind="stable")
        xs, ys, es = ([seq[k] for k in order] for seq in (xs, ys, es))
    ax.errorbar(xs, ys, yerr=es, marker="o", ms=4, capsize=2, lw=1.0, color="k",
                label="mean ± 1 SEM")
    k = optimum(np.array(ys), best)
    if k is not None:  # a ring around the point: the point and its error bar stay visible
        ax.plot(xs[k], ys[k], marker="o", ms=13, mfc="none", mec="#ff7f0e", mew=2.0, ls="",
                label=f"best: {ys[k]:.3g} at {axis.key} = {_label(values_at(axis, xs[k]))}")
    ax.margins(0.08)
    if all(axis_number(v) is None for v in axis.values):
        ax.set_xticks(range(len(axis.values)), [_label(v) for v in axis.values])
    ax.set_xlabel(xlabel)
    ax.set_ylabel(label)
    figs.headroom_legend(ax)


def _scatter(plan, axes: list[Axis], by_point, column, label, best):
    """A sampled sweep: its points in the plane of each pair of axes, coloured by the metric
    on the maps' colour scale, the best point ringed and named in every panel's title."""
    pairs = list(itertools.combinations(range(len(axes)), 2))
    nrows, ncols = figs.grid_shape(len(pairs), max_cols=3)
    fig, grid = figs.subplots(nrows, ncols, size=4.2)
    shown = [p for p in plan.points
             if by_point.get(p.index) is not None and by_point[p.index].get(column) is not None]
    z = np.array([float(by_point[p.index][column]) for p in shown])
    coords = {a.key: np.array([axis_number(p.values[a.key]) for p in shown], dtype=float)
              for a in axes}
    norm, cmap = _norm(z[np.isfinite(z)], best, column)
    k = optimum(z, best)
    image = None
    for n, (i, j) in enumerate(pairs):
        ax = grid[n // ncols, n % ncols]
        x_axis, y_axis = axes[i], axes[j]
        x, y = coords[x_axis.key], coords[y_axis.key]
        image = ax.scatter(x, y, c=z, norm=norm, cmap=cmap, s=30, edgecolors="k",
                           linewidths=0.4, zorder=2)
        if k is not None:  # a ring around the best point: its colour stays readable
            ax.plot(x[k], y[k], marker="o", ms=14, mfc="none", mec="k", mew=2.0, ls="",
                    zorder=3)
            ax.set_title(f"best (ringed): {z[k]:.3g} at\n{x_axis.key} = {_label(x[k])}, "
                         f"{y_axis.key} = {_label(y[k])}", fontsize=figs.SMALL)
        for axis, setter in ((x_axis, ax.set_xscale), (y_axis, ax.set_yscale)):
            if axis.scale == "log":
                setter("log")
        ax.set_xlabel(axis_label(plan, x_axis))
        ax.set_ylabel(axis_label(plan, y_axis))
        ax.margins(0.06)
    figs.hide_unused(grid, len(pairs))
    fig.colorbar(image, ax=grid.ravel().tolist()[:len(pairs)], shrink=0.8, label=label)
    return fig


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
