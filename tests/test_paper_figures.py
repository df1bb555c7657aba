"""The Figs 2–3 workflows: what they compute agrees with the closed forms."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from helpers.figure_checks import assert_checklist

from hybridloop import load_scenario, run_scenario, shape_from_moduli
from hybridloop.models.materials import ElementState

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def run(tmp_path, figures):
    """Run a shipped scenario; every figure it saves must pass the figure checklist."""

    def go(name: str, tmp_path: Path = tmp_path, overrides=()) -> dict:
        scenario = load_scenario(ROOT / "scenarios" / name, list(overrides))
        folder = run_scenario(scenario, tmp_path / "out")
        summary = json.loads((folder / "summary.json").read_text())
        assert sorted(f"figures/{k}.png" for k in figures) == sorted(summary["figures"])
        for fig in figures.values():
            assert_checklist(fig)
        summary["_figures"] = dict(figures)
        return summary

    return go


def test_fig2bc_time_domain_material_matches_the_splice_and_eq9(run, tmp_path):
    s = run("paper/fig2bc_sheared_ellipse.toml", tmp_path)
    (cmp,) = s["comparisons"]
    assert cmp["pearson_r"] > 0.999
    shape = s["metrics"]["shape_space"]
    assert shape["W_n_numeric"] == pytest.approx(shape["W_n_closed_form"], abs=2e-3)


def test_fig2a_panels_match_the_closed_form_net_work(run, tmp_path):
    s = run("paper/fig2a_elements.toml", tmp_path)
    assert len(s["comparisons"]) == 4
    for cmp in s["comparisons"]:
        assert cmp["W_numeric_fine"] == pytest.approx(cmp["W_n_closed_form"], abs=2e-3)
    damper = s["comparisons"][1]
    # a damper switched between c_A and c_B absorbs c_B·π·ω·ΔL² plus (c_A−c_B)·ω·β·ΔL²
    beta = shape_from_moduli(1, 0, 0, 0, 0, 0, 1, math.radians(30), math.radians(225))
    cA, cB = 0.6, 0.15
    expected = -np.pi * cB - (cA - cB) * beta.coordinates.beta
    assert damper["W_numeric_fine"] == pytest.approx(expected, abs=2e-3)


def test_generic_loops_workflow_reproduces_eq9_for_a_switched_material(run, tmp_path):
    s = run("examples/tunable_material_loops.toml", tmp_path, ["run.cycles=2"])
    scenario = load_scenario(ROOT / "scenarios" / "examples" / "tunable_material_loops.toml")
    length = scenario.length_protocol()
    a = ElementState(**scenario["model"]["A"]).basis(length)
    b = ElementState(**scenario["model"]["B"]).basis(length)
    closed = shape_from_moduli(a.f0, b.f0, a.storage, b.storage, a.loss, b.loss, a.amplitude,
                               math.radians(45), math.radians(200)).W_n
    # the simulated switch lands on the first sample after each junction: O(ω·dt) error
    assert s["metrics"]["net_work_mean"] == pytest.approx(closed, abs=0.02)
    assert s["metrics"]["cycles_used"] == 2


@pytest.mark.slow
def test_fig3c_traversal_lies_on_the_nyquist_semicircle_and_keeps_ideal_work(run, tmp_path):
    s = run("paper/fig3c_maxwell.toml", tmp_path)
    points = s["metrics"]["frequencies"]
    assert len(points) == 7
    for p in points:
        assert (p["E_storage"] - 0.5) ** 2 + p["E_loss"] ** 2 == pytest.approx(0.25)
    w0 = math.sin(math.radians(30)) - math.sin(math.radians(225))
    assert s["metrics"]["force_scale"] * w0 == pytest.approx(1.5)


def test_fig3c_with_the_printed_degenerate_protocol_is_refused_naming_the_cause():
    from hybridloop import ScenarioError

    with pytest.raises(ScenarioError, match=r"stimulus.off': degenerate protocol: l_a \+ l_b = 0"):
        load_scenario(ROOT / "scenarios" / "paper" / "fig3c_maxwell.toml", ["stimulus.off=210.0"])


def test_loops_keeps_every_asked_cycle_when_dt_does_not_divide_the_period(run, tmp_path):
    s = run("examples/tunable_material_loops.toml", tmp_path,
            ["run.cycles=3", "run.dt=0.01", "length.omega=1.0"])
    assert s["metrics"]["cycles_used"] == 3


def test_fig3b_draws_every_glyph_inside_the_axes(run, tmp_path):
    """Fig 3b: n × n loops, the outer rows and columns not clipped by the frame."""
    s = run("paper/fig3b_shape_space.toml", tmp_path, ["analysis.n=4"])
    (ax,) = s["_figures"]["shape_grid"].axes
    glyph_lines = [line for line in ax.get_lines() if len(line.get_xdata()) > 100]
    assert len(glyph_lines) == 16
    assert s["metrics"]["max_abs_w_net_error"] < 2e-3


def test_the_loop_arrow_avoids_a_jump_and_the_seam_is_closed():
    from hybridloop.figures.axes import arrow_index, close_seam

    n = 256
    phi = 2 * np.pi * np.arange(n) / n
    force = np.sin(phi) + np.where(phi >= np.pi / 4, 2.0, 0.0)  # a switch at 45°: n/8
    x = np.append(np.cos(phi), 1.0)
    y = np.append(force, force[0])
    k = arrow_index(x, y)
    assert k != n // 8 - 1 and abs(y[k + 1] - y[k]) < 0.1, "the arrow sits on the jump"
    drift = 0.3
    closed, step = close_seam(np.sin(phi) + drift * np.arange(n) / n)
    assert step == pytest.approx(-drift, abs=1e-3)
    np.testing.assert_allclose(closed, np.sin(phi), atol=1e-3)
