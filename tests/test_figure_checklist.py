"""Every figure type against docs/figures-checklist.md, checked on the drawn objects.

Each shipped figure is drawn by the run that makes it (at a small size) or by its figure
function on a recording or on sweep rows, and must pass every mechanical item of the
checklist (tests/helpers/figure_checks.py). The checks themselves are tested on figures built to
break one item each, so a check that passes everything would fail here.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from helpers.figure_checks import (
    assert_axes_have_units,
    assert_checklist,
    assert_fonts_readable,
    assert_legends_clear,
    assert_nothing_clipped,
    assert_size,
    assert_titled,
    assert_work_colours,
    synthetic_sweep_rows,
)

from hybridloop import load_scenario, run_scenario

matplotlib.use("Agg")
ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"

# The overrides are the smallest runs that still draw every panel and element of the figure
# (the checks are on the drawn objects, not on the numbers): a work map of 8 x 4 cells at 64
# steps a cycle, a branch of seven points with two loops drawn, an orbit at 64 samples.
RUNS = [  # (shipped scenario, overrides, figures it saves)
    ("examples/crossbridge_basis", ["model.n=2000", "run.replicas=2", "run.cycles=2"],
     {"loops"}),
    ("examples/flowchart_export", [], {"flowchart"}),
    pytest.param("paper/fig6_meanfield", ["analysis.periods=[10.0, 40.0]",
                                          "analysis.max_cycles=4"],
                 {"flowchart", "flowchart_small_amplitude"}, marks=pytest.mark.slow),
    ("examples/recorded_flowchart", [], {"recorded_flowchart"}),
    ("paper/figS1_hill_orbit", ["run.samples_per_cycle=64", "run.dt=0.008"], {"orbit"}),
    ("examples/workmap_maxwell", ["analysis.grid=8", "analysis.frequencies=4",
                                  "analysis.steps_per_cycle=64"], {"work_map"}),
    ("examples/continuation_phase", ["analysis.step=60.0", "analysis.max_step=90.0",
                                     "analysis.loops=2"], {"branch", "work_loops"}),
    pytest.param("examples/workloopR_duration", [], {"loo_loops", "loo_scores", "activation",
                                                     "shape_space"}, marks=pytest.mark.slow),
]


@pytest.mark.parametrize(("name", "overrides", "expected"), RUNS,
                         ids=[(r.values if hasattr(r, "values") else r)[0] for r in RUNS])
def test_every_figure_of_a_run_passes_the_checklist(name, overrides, expected, tmp_path,
                                                    figures):
    folder = run_scenario(load_scenario(SCENARIOS / f"{name}.toml", overrides),
                          tmp_path / "out")
    summary = json.loads((folder / "summary.json").read_text())
    assert set(figures) == expected
    assert sorted(summary["figures"]) == sorted(f"figures/{k}.png" for k in expected)
    for fig in figures.values():
        assert_checklist(fig)


def test_the_analyze_figure_passes_the_checklist_and_says_what_it_shows():
    from hybridloop.data.read import read_recording
    from hybridloop.figures.recordings import recording_figure

    rec = read_recording(ROOT / "tests" / "data" / "workloop.ddf")
    fig = recording_figure(rec, rec.analyze("lo", "2:4"), "lo")  # cycles 2 to 4
    assert_checklist(fig)
    (ax,) = fig.axes
    assert ax.get_title() == "workloop.ddf: 3 kept cycles as work loops"
    # the peaks keep a margin to the frame (the shading once pinned the view to them)
    f_max = max(np.max(line.get_ydata()) for line in ax.get_lines())
    y0, y1 = ax.get_ylim()
    assert y1 - f_max > 0.03 * (y1 - y0)


def _sweep_figures(monkeypatch, tmp_path, name: str, record: str, over=(), one_axis=False):
    import matplotlib.pyplot as plt

    from hybridloop.sweep.figures import sweep_figures
    from hybridloop.sweep.plan import plan_sweep

    plan = plan_sweep(load_scenario(SCENARIOS / f"{name}.toml"), list(over))
    if one_axis:
        plan.axes = [a for a in plan.axes if a.key == "stimulus.on"]
        plan.points = [p for p in plan.points if p.values.get("duration") == 90.0]
    kept = []
    close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: (kept.append(fig), close(fig)))
    written = sweep_figures(tmp_path, plan, synthetic_sweep_rows(plan, record))
    assert len(written) == len(kept)
    return dict(zip((Path(w).stem for w in written), kept, strict=True))


def test_sweep_heat_maps_pass_the_checklist_with_units_and_work_green_red_at_zero(
        monkeypatch, tmp_path):
    from matplotlib.colors import CenteredNorm

    figs = _sweep_figures(monkeypatch, tmp_path, "examples/crossbridge_phase_duration", "run")
    (fig,) = figs.values()
    assert_checklist(fig)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "stimulus.on (degrees)"
    assert ax.get_ylabel() == "duration (degrees, as stimulus.off)"
    image = ax.get_images()[0]
    assert isinstance(image.norm, CenteredNorm) and image.norm.vcenter == 0.0
    cells = [t for t in ax.texts if t.get_gid() == "cell"]
    assert len(cells) == 48 and all(t.get_fontsize() >= 8 for t in cells)
    # the best cell is outlined, and its label is still drawn
    (outline,) = ax.patches
    best = np.nanargmax(image.get_array())
    i, j = np.unravel_index(best, image.get_array().shape)
    assert outline.get_xy() == (j - 0.5, i - 0.5)
    assert any(t.get_position() == (j, i) for t in cells)


@pytest.mark.slow
def test_sweep_maps_of_three_axes_and_one_axis_pass_the_checklist(monkeypatch, tmp_path):
    figs = _sweep_figures(monkeypatch, tmp_path, "paper/fig6_validity_map", "comparison")
    assert set(figs) == {"sweep_pearson_r", "sweep_work_ratio", "sweep_net_work_reference"}
    for fig in figs.values():
        assert_checklist(fig)
        assert fig.axes[0].get_title().startswith("analysis.periods = 10 1/k_a")
    assert figs["sweep_work_ratio"].axes[0].get_images()[0].norm.vcenter == 1.0
    (line,) = _sweep_figures(monkeypatch, tmp_path, "examples/crossbridge_phase_duration",
                             "run", one_axis=True).values()
    assert_checklist(line)


@pytest.mark.slow
def test_the_continuation_figure_plots_log_multipliers_against_the_parameter(tmp_path,
                                                                            figures):
    scenario = load_scenario(SCENARIOS / "examples" / "continuation_hill_frequency.toml",
                             ["analysis.loops=0"])
    folder = run_scenario(scenario, tmp_path / "out")
    fig = figures["branch"]
    moduli = next(ax for ax in fig.axes if ax.get_ylabel().startswith("log10 |μ|"))
    assert moduli.get_xlabel() == "length.omega (rad per model time)"
    rows = [line.split(",") for line in (folder / "tables" / "branch.csv").read_text()
            .splitlines()[1:]]
    drawn = np.concatenate([line.get_ydata() for line in moduli.get_lines()
                            if line.get_label().startswith("period 1")])
    largest = np.array([float(r[3]) for r in rows])  # max_abs_multiplier
    assert np.max(drawn) == pytest.approx(np.log10(largest.max()), rel=1e-6)
    assert np.all(largest < 1e-2)  # the case whose complex plane was one dot at 0


def test_a_run_lists_its_figures_before_the_folder_which_stays_the_last_line(tmp_path,
                                                                            capsys):
    from hybridloop.cli.main import cli

    out = tmp_path / "r"
    assert cli(["run", "examples/tunable_material_loops", "--out", str(out),
                "--set", "run.cycles=2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines == [f"figure: {out / 'figures' / 'loops.png'}", str(out)]
    assert (out / "figures" / "loops.png").is_file()
    assert cli(["run", "examples/tunable_material_loops", "--out", str(out), "--overwrite",
                "--quiet", "--set", "run.cycles=2"]) == 0
    assert capsys.readouterr().out.splitlines() == [str(out)]


# The checks catch what they are for: one broken figure each.

def _figure(panels: int = 1):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, panels, figsize=(3.0 * panels, 3.0), squeeze=False)
    for ax in axes[0]:
        ax.plot([0, 1], [0, 1], label="a line")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (s)")
    fig.suptitle("a figure")
    return fig, axes[0]


def test_the_checks_pass_a_plain_figure_and_fail_each_broken_one():
    from matplotlib.colors import Normalize, TwoSlopeNorm

    fig, (ax,) = _figure()
    assert_checklist(fig)
    ax.set_ylim(0.2, 0.8)
    with pytest.raises(AssertionError, match="clipped"):
        assert_nothing_clipped(fig)
    fig, (ax,) = _figure()
    ax.plot([0.5], [2.0], "o")  # a marker outside the view
    ax.set_ylim(0, 1)
    with pytest.raises(AssertionError, match="clipped"):
        assert_nothing_clipped(fig)
    fig, (ax,) = _figure()
    ax.set_xlabel("x")
    with pytest.raises(AssertionError, match="no unit"):
        assert_axes_have_units(fig)
    fig, (ax,) = _figure()
    ax.legend(loc="center", fontsize=10)  # on the diagonal
    with pytest.raises(AssertionError, match="covers"):
        assert_legends_clear(fig)
    fig, (ax,) = _figure()
    ax.tick_params(labelsize=6)
    with pytest.raises(AssertionError, match="6 pt < 8 pt"):
        assert_fonts_readable(fig)
    fig, _ = _figure(3)
    with pytest.raises(AssertionError, match="3 panels in"):
        assert_size(fig)
    fig, (ax,) = _figure()
    fig.suptitle("")
    with pytest.raises(AssertionError, match="no title"):
        assert_titled(fig)
    for norm, cmap, match in ((Normalize(-1, 1), "RdYlGn", "Normalize"),
                              (TwoSlopeNorm(0.0, -1, 1), "viridis", "not red"),
                              (TwoSlopeNorm(0.0, -1, 1), "RdYlGn_r", "not red")):
        fig, (ax,) = _figure()
        image = ax.imshow(np.array([[-1.0, 1.0]]), norm=norm, cmap=cmap)
        fig.colorbar(image, ax=ax, label="net work W (J)")
        with pytest.raises(AssertionError, match=match):
            assert_work_colours(fig)
