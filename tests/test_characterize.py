"""The `characterize` analysis: force–stimulus against the ε = 1 closed form, frequency
response against the Maxwell body's and the standard linear solid's closed-form moduli,
the Hill-equation fit, and the protocols refused on models they do not make sense for."""

import csv
import json
import math
import re

import numpy as np
import pytest
from helpers.figure_checks import assert_nothing_clipped

from hybridloop.core.errors import ScenarioError
from hybridloop.figures.characterize import force_stimulus_figure, frequency_response_figure
from hybridloop.fitting.characterize import HillEquation, fit_hill_equation, sinusoid_response
from hybridloop.models.viscoelastic import MaxwellArm, ViscoelasticModel, ViscoelasticState
from hybridloop.scenario.load import load_scenario
from hybridloop.workflows.runner import run_scenario

MAXWELL = """
name = "characterize_maxwell"
[model]
type = "maxwell"
A = { force = 1.0, stiffness = 2.0, viscosity = 0.5 }
[length]
type = "isometric"
[stimulus]
type = "constant"
value = 1.0
[analysis]
type = "characterize"
protocols = ["frequency-response"]
settle = 10.0
frequency_response = { omegas = [0.1, 0.3, 1.0, 2.0, 4.0, 8.0, 16.0, 30.0] }
"""

MEANFIELD = """
name = "characterize_meanfield"
[model]
type = "crossbridge-meanfield"
[length]
type = "isometric"
[stimulus]
type = "constant"
value = 0.15
[analysis]
type = "characterize"
protocols = ["force-stimulus"]
settle = 0.0
average = 1.0
force_stimulus = { levels = [0.007, 0.02, 0.05, 0.15, 0.4, 1.0] }
"""


def _scenario(tmp_path, text, overrides=None):
    path = tmp_path / "s.toml"
    path.write_text(text)
    return load_scenario(path, overrides or [])


def _table(folder, name):
    with open(folder / "tables" / name, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def maxwell_closed_form(k, c, omega):
    """E′ = k(ωτ)²/(1+(ωτ)²), E″ = kωτ/(1+(ωτ)²), τ = c/k."""
    wt = np.asarray(omega) * c / k
    return k * wt**2 / (1 + wt**2), k * wt / (1 + wt**2)


def test_maxwell_frequency_response_equals_its_closed_form_moduli(tmp_path):
    out = run_scenario(_scenario(tmp_path, MAXWELL), tmp_path / "run")
    header, table = _table(out, "frequency_response.csv")
    assert header == ["omega", "storage", "loss"]
    storage, loss = maxwell_closed_form(2.0, 0.5, table[:, 0])
    np.testing.assert_allclose(table[:, 1], storage, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(table[:, 2], loss, rtol=1e-6, atol=1e-9)
    metrics = json.loads((out / "summary.json").read_text())["metrics"]["frequency_response"]
    assert metrics["omega_loss_peak"] == 4.0  # the grid point nearest 1/τ = 4
    assert (out / "figures" / "frequency_response.png").is_file()


def test_sls_frequency_response_equals_its_closed_form_moduli():
    k_inf, arms = 0.5, [(1.0, 1.0), (2.0, 0.5)]
    state = ViscoelasticState(0.3, k_inf, tuple(MaxwellArm(k, c) for k, c in arms))
    model = ViscoelasticModel(state, state)
    for omega in (0.2, 1.0, 5.0, 20.0, 60.0):
        r = sinusoid_response(model, 1.0, 0.0, 0.01, omega, settle=25.0, cycles=2,
                              samples_per_cycle=256, dt=0.01)
        parts = [maxwell_closed_form(k, c, omega) for k, c in arms]
        assert r.storage == pytest.approx(k_inf + sum(p[0] for p in parts), rel=1e-6)
        assert r.loss == pytest.approx(sum(p[1] for p in parts), rel=1e-6)
        assert r.f0 == pytest.approx(0.3, abs=1e-9)


def test_meanfield_force_stimulus_rises_to_the_eps1_closed_form(tmp_path):
    out = run_scenario(_scenario(tmp_path, MEANFIELD), tmp_path / "run")
    header, table = _table(out, "force_stimulus.csv")
    assert header == ["stimulus", "force"]
    force = table[:, 1]
    assert np.all(np.diff(force) > 0)
    metrics = json.loads((out / "summary.json").read_text())["metrics"]["force_stimulus"]
    assert metrics["closed_form_eps1"] == pytest.approx(0.35686, abs=5e-6)
    assert force[-1] == pytest.approx(metrics["closed_form_eps1"], rel=1e-4)
    assert 0.007 < metrics["hill_half"] < 0.05  # half the plateau: between the levels
    assert metrics["hill_coefficient"] > 0


def test_hill_equation_fit_recovers_the_curve_it_was_drawn_from():
    truth = HillEquation(2.5, 0.03, 2.2)
    levels = np.geomspace(0.003, 1.0, 9)
    fit = fit_hill_equation(levels, truth(levels))
    assert fit.f_max == pytest.approx(2.5, rel=1e-6)
    assert fit.half == pytest.approx(0.03, rel=1e-6)
    assert fit.coefficient == pytest.approx(2.2, rel=1e-6)
    assert fit_hill_equation([0.1, 0.2], [1.0, 2.0]) is None  # two points fix no three numbers


@pytest.mark.parametrize(("overrides", "key", "words"), [
    (['analysis.protocols=["ktr"]'], "analysis.protocols", "got 'ktr'"),
    (['analysis.protocols=["force-stimulus", "force-stimulus"]'], "analysis.protocols",
     "listed twice"),
    (["analysis.frequency_response.omegas=[1.0, 2.0]"], "analysis.frequency_response.omegas",
     "at least 8"),
    (["analysis.force_stimulus.levels=[0.5, 0.2, 1.0]"], "analysis.force_stimulus.levels",
     "increasing"),
    (["analysis.force_stimulus.levels=[0.5, 2.0]"], "analysis.force_stimulus.levels",
     "levels in [0, 1]"),
])
def test_bad_characterize_keys_are_refused_naming_the_key(tmp_path, overrides, key, words):
    with pytest.raises(ScenarioError, match=re.escape(words)) as err:
        _scenario(tmp_path, MAXWELL.replace('protocols = ["frequency-response"]\n', ""),
                  overrides)
    assert key in str(err.value) and "\n" not in str(err.value)


def test_figures_show_every_point_unclipped_with_units():
    levels = np.array([0.01, 0.1, 1.0])
    fig = force_stimulus_figure("t", levels, np.array([0.1, 0.3, 0.35]), None,
                                HillEquation(0.35, 0.02, 2.0),
                                {"stimulus": "ε", "force": "k·d", "length": "d",
                                 "omega": "rad"}, 0.35686)
    assert_nothing_clipped(fig)
    ax = fig.axes[0]
    assert "(ε)" in ax.get_xlabel() and "(k·d)" in ax.get_ylabel()
    omega = np.geomspace(0.1, 10, 8)
    storage, loss = maxwell_closed_form(1.0, 1.0, omega)
    fig = frequency_response_figure("t", omega, storage, loss, None, None,
                                    {"force": "F", "length": "L", "omega": "rad/s"},
                                    {"work-loop ω": 1.0})
    assert_nothing_clipped(fig)
    bode, nyquist = fig.axes[:2]
    assert "rad/s" in bode.get_xlabel() and "F/L" in nyquist.get_ylabel()
    assert min(t.get_fontsize() for t in fig.findobj(lambda a: hasattr(a, "get_fontsize"))
               if getattr(t, "get_text", lambda: "x")()) >= 8
    assert math.isclose(max(nyquist.get_lines()[0].get_ydata()), max(loss))
