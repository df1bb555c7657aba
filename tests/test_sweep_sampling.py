"""Sweeps that sample (`[sweep] mode = "lhs"` or `"sobol"`): a design stratified on every
axis, Sobol' points more even than random ones, the same points for the same seed however
the sweep runs, a half-finished sweep resumed into the same table, scatter maps, and bad
input refused in one line before anything runs."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import numpy as np
import pytest
from helpers.figure_checks import assert_checklist, synthetic_sweep_rows
from scipy.stats import qmc

from hybridloop import ScenarioError, load_scenario
from hybridloop.cli.main import cli
from hybridloop.sweep.engine import run_sweep
from hybridloop.sweep.plan import plan_sweep

ROOT = Path(__file__).resolve().parents[1]
TUNABLE = ROOT / "scenarios" / "examples" / "tunable_material_loops.toml"
HILL_LHS = ROOT / "scenarios" / "examples" / "sweep_lhs_hill.toml"

# The elements model (deterministic, well under 1 s per point): onset × duration, sampled.
SAMPLED = """
[sweep]
mode = "{mode}"
points = {points}
seed = {seed}
"stimulus.on" = [0.0, 300.0]
duration = {{ min = 30.0, max = 180.0, scale = "log" }}
[sweep.set]
"stimulus.off" = "(stimulus.on + duration) % 360"
"""


def write(tmp_path: Path, mode: str = "lhs", points: int = 8, seed: int = 3,
          name: str = "sampled.toml", text: str | None = None) -> Path:
    path = tmp_path / name
    path.write_text(TUNABLE.read_text() + (text if text is not None else SAMPLED.format(
        mode=mode, points=points, seed=seed)))
    return path


def unit(plan) -> np.ndarray:
    """The plan's points mapped back onto [0, 1)^d through each axis's bounds and scale."""
    cols = []
    for axis in plan.axes:
        lo, hi = axis.bounds
        v = np.array([p.values[axis.key] for p in plan.points])
        if axis.scale == "log":
            v, lo, hi = np.log(v), np.log(lo), np.log(hi)
        cols.append((v - lo) / (hi - lo))
    return np.column_stack(cols)


def test_the_latin_hypercube_has_one_point_in_each_bin_of_every_axis():
    plan = plan_sweep(load_scenario(HILL_LHS))  # the shipped example: 32 points, 3 axes
    n = len(plan.points)
    assert n == 32 and plan.design == {"points": 32, "seed": 1}
    bins = np.floor(unit(plan) * n).astype(int)
    for j, axis in enumerate(plan.axes):
        assert sorted(bins[:, j]) == list(range(n)), f"{axis.key}: one point per bin"
    taus = [p.values["tau"] for p in plan.points]
    assert 0.005 <= min(taus) and max(taus) <= 0.2
    assert max(taus) / min(taus) > 20, "log scale: the points span the decades"
    p = plan.points[5]
    assert p.overrides["model.A.tau"] == p.overrides["model.B.tau"] == p.values["tau"]
    assert p.overrides["stimulus.off"] == (p.values["stimulus.on"] + p.values["duration"]) % 360


def test_the_points_are_scipys_design_scaled_onto_the_bounds(tmp_path: Path):
    plan = plan_sweep(load_scenario(write(tmp_path, points=16, seed=11)))
    reference = qmc.LatinHypercube(2, rng=np.random.default_rng(11)).random(16)
    on = [p.values["stimulus.on"] for p in plan.points]
    duration = [p.values["duration"] for p in plan.points]
    assert on == pytest.approx(300.0 * reference[:, 0], rel=1e-12, abs=1e-12)
    assert duration == pytest.approx(30.0 * 6.0 ** reference[:, 1], rel=1e-12)


def test_sobol_points_are_more_even_than_random_points(tmp_path: Path):
    n = 32
    plan = plan_sweep(load_scenario(write(tmp_path, mode="sobol", points=n)))
    sobol = qmc.discrepancy(unit(plan))
    rng = np.random.default_rng(2026)
    random = [qmc.discrepancy(rng.random((n, 2))) for _ in range(100)]
    # centred L2 discrepancy: ~6e-4 for this design, 2.6e-3 to 0.05 for 100 random ones
    assert sobol < min(random)
    lhs = plan_sweep(load_scenario(write(tmp_path, mode="lhs", points=n, name="l.toml")))
    assert qmc.discrepancy(unit(lhs)) < np.median(random)


def test_the_same_seed_gives_the_same_points_and_another_seed_others(tmp_path: Path):
    def values(seed: int, name: str, over=()) -> list:
        plan = plan_sweep(load_scenario(write(tmp_path, seed=seed, name=name)), list(over))
        return [tuple(p.values.values()) for p in plan.points]

    first = values(3, "a.toml")
    assert values(3, "b.toml") == first, "a copy of the file: the same points, bit for bit"
    assert values(4, "c.toml") != first
    # --set changes the runs, not the design
    plan = plan_sweep(load_scenario(write(tmp_path, seed=3, name="d.toml"),
                                    ["length.omega=1.5"]))
    assert [tuple(p.values.values()) for p in plan.points] == first
    # --over KEY=MIN,MAX replaces an axis's bounds in place: its column of the design stays
    moved = values(3, "e.toml", ["stimulus.on=0,150"])
    assert [v[0] for v in moved] == pytest.approx([v[0] / 2 for v in first], rel=1e-12)
    assert [v[1] for v in moved] == [v[1] for v in first]


def _table(folder: Path) -> list[dict]:
    with (folder / "sweep.csv").open() as handle:
        return list(csv.DictReader(handle))


@pytest.mark.slow
def test_a_half_finished_sampled_sweep_resumes_into_the_same_table(tmp_path: Path):
    path = write(tmp_path, points=6)
    plan = plan_sweep(load_scenario(path))
    assert run_sweep(plan, tmp_path / "whole", workers=2, threads=1)["status"] == "complete"
    whole = _table(tmp_path / "whole")
    assert len({r["net_work"] for r in whole}) == 6, "the points differ"
    # what an interrupted sweep leaves: some point folders, no table
    half = tmp_path / "half"
    shutil.copytree(tmp_path / "whole", half)
    for name in ("p0001", "p0002", "p0004"):
        shutil.rmtree(half / "points" / name)
    (half / "sweep.csv").unlink()
    again = plan_sweep(load_scenario(path))  # planned anew, as `--resume` does
    result = run_sweep(again, half, workers=1, threads=1, resume=True)
    assert result["counts"] == {"done": 6, "failed": 0}
    assert _table(half) == whole
    manifest = (half / "sweep.json").read_text()
    assert '"design": {\n  "points": 6,\n  "seed": 3\n }' in manifest
    assert '"scale": "log"' in manifest
    other = plan_sweep(load_scenario(write(tmp_path, points=6, seed=4, name="other.toml")))
    with pytest.raises(Exception, match="--resume: this run is not point 0"):
        run_sweep(other, half, workers=1, threads=1, resume=True)


def test_a_sampled_sweep_maps_as_a_scatter_coloured_by_the_metric(tmp_path: Path,
                                                                  monkeypatch):
    import matplotlib.pyplot as plt
    from matplotlib.collections import PathCollection

    from hybridloop.sweep.figures import sweep_figures

    kept: list = []
    close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: (kept.append(fig), close(fig)))
    plan = plan_sweep(load_scenario(HILL_LHS))
    rows = synthetic_sweep_rows(plan, "run")
    assert sweep_figures(tmp_path, plan, rows) == ["figures/sweep_net_work.png"]
    (fig,) = kept
    assert_checklist(fig)
    panels = [ax for ax in fig.axes if ax.get_visible()
              and any(isinstance(c, PathCollection) for c in ax.collections)]
    assert len(panels) == 3, "one panel per pair of the 3 axes"
    work = np.array([r["net_work"] for r in rows])
    best = plan.points[int(np.argmax(work))].values
    for ax in panels:
        (dots,) = [c for c in ax.collections if isinstance(c, PathCollection)]
        assert np.array_equal(dots.get_array(), work), "every point, coloured by its value"
        assert dots.norm.vcenter == 0.0
        x_key, y_key = (label.split(" (")[0] for label in (ax.get_xlabel(), ax.get_ylabel()))
        (ring,) = ax.get_lines()
        assert (ring.get_xdata()[0], ring.get_ydata()[0]) == (best[x_key], best[y_key])
        assert ax.get_yscale() == ("log" if y_key == "tau" else "linear")


def test_one_sampled_axis_plots_the_metric_along_it_in_order(tmp_path: Path, monkeypatch):
    import matplotlib.pyplot as plt

    from hybridloop.sweep.figures import sweep_figures

    kept: list = []
    close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: (kept.append(fig), close(fig)))
    one = plan_sweep(load_scenario(write(tmp_path, text='[sweep]\nmode = "lhs"\npoints = 8\n'
                                         '"stimulus.on" = [0.0, 300.0]\n')))
    sweep_figures(tmp_path, one, synthetic_sweep_rows(one, "run"))
    (line,) = kept
    assert_checklist(line)
    xs = line.axes[0].get_lines()[0].get_xdata()
    assert len(xs) == 8 and list(xs) == sorted(xs)


BAD = [  # (text after the tunable scenario, fragment of the one line)
    ('[sweep]\nmode = "latin"\n"stimulus.on" = [0.0, 90.0]\n',
     "key 'sweep.mode': expected one of 'grid', 'zip', 'lhs', 'sobol', got 'latin'"),
    ('[sweep]\nmode = "lhs"\npoints = 1\n"stimulus.on" = [0.0, 90.0]\n',
     "key 'sweep.points': expected an integer from 2 to 100000, got 1"),
    ('[sweep]\nmode = "lhs"\n"stimulus.on" = [0.0, 90.0]\n',
     "key 'sweep.points': mode = \"lhs\" needs points = N, an integer from 2 to 100000"),
    ('[sweep]\nmode = "sobol"\npoints = 100\n"stimulus.on" = [0.0, 90.0]\n',
     "key 'sweep.points': mode = \"sobol\" needs a power of 2 (its points are balanced only "
     "then), got 100: take 64 or 128, or mode = \"lhs\", which takes any number"),
    ('[sweep]\nmode = "lhs"\npoints = 4\n"stimulus.on" = [90.0, 0.0]\n',
     "key 'sweep.stimulus.on': expected min < max, got min = 90.0, max = 0.0"),
    ('[sweep]\nmode = "lhs"\npoints = 4\n"stimulus.on" = [0.0, 90.0, 180.0]\n',
     "key 'sweep.stimulus.on': expected [min, max] (two numbers) or { min = .., max = ..[, "
     "scale = \"log\"] }: mode = \"lhs\" samples each axis between its bounds, got a list of "
     "3 values [0.0, 90.0, 180.0]"),
    ('[sweep]\nmode = "lhs"\npoints = 4\n"stimulus.on" = { start = 0, stop = 90, num = 4 }\n',
     "got a table with keys start, stop, num"),
    ('[sweep]\nmode = "lhs"\npoints = 4\n"length.omega" = { min = 0.0, max = 2.0, scale = '
     '"log" }\n', "key 'sweep.length.omega': a log scale needs min > 0, got min = 0.0"),
    ('[sweep]\nmode = "lhs"\npoints = 4\nseed = -1\n"stimulus.on" = [0.0, 90.0]\n',
     "key 'sweep.seed': with mode = \"lhs\", seed is the design's seed: expected an integer "
     ">= 0, got -1"),
    ('[sweep]\npoints = 4\n"stimulus.on" = [0.0, 90.0]\n',
     "key 'sweep.points': points = N is for mode = \"lhs\" or \"sobol\""),
    ('[sweep]\n"stimulus.on" = { min = 0.0, max = 90.0 }\n',
     "got keys min, max ({min, max} bounds are for mode = \"lhs\" or \"sobol\")"),
]


@pytest.mark.parametrize("text, fragment", BAD, ids=range(len(BAD)))
def test_bad_sampled_sweeps_are_one_line_before_anything_runs(tmp_path: Path, capsys, text,
                                                              fragment):
    out = tmp_path / "out"
    assert cli(["sweep", str(write(tmp_path, text=text)), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hybridloop: ") and err.count("\n") == 1
    assert fragment in err
    assert not out.exists(), "nothing ran"


def test_an_over_range_in_a_sampled_sweep_is_refused_naming_the_bounds(tmp_path: Path):
    with pytest.raises(ScenarioError, match=r"key '--over stimulus.on': .* got a list of 4 "
                       r"values \[0, 30, 60, 90\] \(--over KEY=MIN,MAX\)"):
        plan_sweep(load_scenario(write(tmp_path)), ["stimulus.on=0:90:4"])
    assert cli(["validate", str(write(tmp_path, name="ok.toml"))]) == 0
