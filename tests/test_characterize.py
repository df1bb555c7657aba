"""The `characterize` analysis: force–stimulus against the ε = 1 closed form, frequency
response against the Maxwell body's and the standard linear solid's closed-form moduli,
force–velocity against the ε = 1 Huxley ODE and the Hill model's own F_V, the fits, and
the protocols refused where they do not make sense."""

import csv
import json
import math
import re

import numpy as np
import pytest
from helpers.figure_checks import assert_nothing_clipped

from hybridloop.core.errors import ScenarioError
from hybridloop.figures.characterize import force_stimulus_figure, frequency_response_figure
from hybridloop.fitting.characterize import (
    HillEquation,
    HillHyperbola,
    fit_hill_equation,
    fit_hill_hyperbola,
    fit_redevelopment,
    ramp_force,
    release_restretch,
    sinusoid_response,
)
from hybridloop.models.hill import HillModel, HillState, hill_force
from hybridloop.models.meanfield.model import MeanfieldModel
from hybridloop.models.meanfield.rhs import MeanfieldParams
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


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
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
    (['analysis.protocols=["T3"]'], "analysis.protocols", "got 'T3'"),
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


def huxley_force_velocity(v, D=100.0, E=1.0, K=0.2):
    """Steady tension at ε = 1 while shortening at v > 0: an independent-site (Huxley) model.

    At ε = 1 a detached site attaches at rate 1 (model time 1/k_a) with a strain drawn from
    φ = N(0, 1/D), an attached motor detaches at g(x) = e^(−E(x+1))/K and pulls with x + 1,
    and shortening moves every attached strain at dx/dt = −v. The steady density n(x) of
    attached motors per site obeys −v n′ = (1 − ρ) φ − g n with n(+∞) = 0; with
    n = (1 − ρ) u, u′ = (g u − φ)/v integrated from +∞ downward, ρ = I/(1 + I) with
    I = ∫u, and the tension is (1 − ρ) ∫(x + 1) u.
    """
    from scipy.integrate import solve_ivp

    sig = D ** -0.5

    def rhs(x, z):
        phi = math.exp(-0.5 * x * x * D) / (math.sqrt(2 * math.pi) * sig)
        u = z[0]
        return [(math.exp(-E * (x + 1)) / K * u - phi) / v, -u, -(x + 1) * u]

    sol = solve_ivp(rhs, [12 * sig, -12 * sig - 40 * v], [0.0, 0.0, 0.0], method="Radau",
                    rtol=1e-11, atol=1e-14)
    integral, moment = sol.y[1, -1], sol.y[2, -1]
    rho = integral / (1 + integral)
    return (1 - rho) * moment


def test_huxley_reference_tends_to_the_isometric_closed_form():
    assert huxley_force_velocity(1e-3) == pytest.approx(0.35686, rel=2e-3)


def test_meanfield_force_velocity_at_eps1_solves_the_huxley_ode():
    model = MeanfieldModel(MeanfieldParams(), engine="numpy")
    for v in (0.1, 0.5, 2.0):
        force = ramp_force(model, 1.0, 0.0, v, settle=0.0, ramp=6.0, average=0.0, dt=0.1)
        assert force == pytest.approx(huxley_force_velocity(v), rel=1e-3)  # the issue asks 1 %


def test_hill_force_velocity_is_its_own_force_velocity_function():
    model = HillModel(HillState(1.0, 0.02), HillState(0.5, 0.04))
    velocities = np.array([0.0, 0.25, 0.5, 1.0, 2.0, 4.0])
    forces = [ramp_force(model, 1.0, 1.0, v, settle=0.05, ramp=0.05, average=0.0,
                         dt=0.0005) for v in velocities]
    np.testing.assert_allclose(forces, hill_force(1.0, 1.0, -velocities), rtol=1e-9)


def test_hill_hyperbola_fit_recovers_the_hyperbola_it_was_drawn_from():
    truth = HillHyperbola(0.8, 0.2, 1.5)
    v = np.linspace(0.0, 5.0, 7)
    fit = fit_hill_hyperbola(v, truth(v))
    assert (fit.f0, fit.a, fit.b) == pytest.approx((0.8, 0.2, 1.5), rel=1e-6)
    assert fit.v_max == pytest.approx(6.0, rel=1e-6)


def test_force_velocity_on_the_taichi_mean_field_is_refused_in_one_line(tmp_path):
    with pytest.raises(ScenarioError, match="set model.engine = \"numpy\"") as err:
        _scenario(tmp_path, MEANFIELD, ['analysis.protocols=["force-velocity"]'])
    assert "model.engine" in str(err.value) and "\n" not in str(err.value)


MAXWELL_STEPS = MAXWELL.split("[analysis]")[0].replace(
    '"characterize_maxwell"', '"characterize_maxwell_steps"') + """[run]
dt = 0.001
[analysis]
type = "characterize"
protocols = ["length-steps", "ktr"]
settle = 2.0
length_steps = { steps = [-0.5, -0.1, 0.25], duration = 0.05, recovery = 0.3 }
ktr = { release = 0.3, duration = 0.01, hold = 0.2, redevelop = 3.0 }
"""


def test_maxwell_length_steps_and_ktr_equal_their_closed_forms(tmp_path):
    """A step ΔL in δ from rest stretches the spring to x = (ΔL/δ) τ (1 − e^(−δ/τ)), which
    then relaxes as e^(−t/τ): T1 = F0 + k x, T2 = F0 + k x e^(−r/τ); after the restretch the
    force relaxes with the single rate 1/τ, so ktr = k/c."""
    out = run_scenario(_scenario(tmp_path, MAXWELL_STEPS), tmp_path / "run")
    header, table = _table(out, "length_steps.csv")
    assert header == ["step", "T1", "T2"]
    k, tau, d, r = 2.0, 0.25, 0.05, 0.3
    x = table[:, 0] / d * tau * (1 - math.exp(-d / tau))
    np.testing.assert_allclose(table[:, 1], 1 + k * x, rtol=1e-9)
    np.testing.assert_allclose(table[:, 2], 1 + k * x * math.exp(-r / tau), rtol=1e-9)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["metrics"]["ktr"]["ktr"] == pytest.approx(1 / tau, rel=1e-8)
    assert [run["csv"] for run in summary["runs"]] == ["traces/ktr.csv"]
    assert {"length_steps.png", "ktr.png"} <= {p.name for p in (out / "figures").iterdir()}


@pytest.mark.slow
def test_monte_carlo_force_velocity_at_eps1_solves_the_huxley_ode_up_to_its_dt_bias():
    """The Monte Carlo is first order in dt: its Richardson extrapolation 2F(dt/2) − F(dt)
    lies within 4 standard errors of the Huxley reference (N = 20,000, 4 replicas)."""
    from hybridloop.models.crossbridge import CrossbridgeModel, CrossbridgeParams

    def mean_sem(dt):
        model = CrossbridgeModel(CrossbridgeParams(n=20000, initial="equilibrated",
                                                   equilibrate=20.0))
        forces = [ramp_force(model, 1.0, 0.0, 0.5, settle=0.0, ramp=6.0, average=4.0, dt=dt,
                             seed=seed) for seed in range(4)]
        return np.mean(forces), np.std(forces, ddof=1) / 2

    coarse, fine = mean_sem(0.02), mean_sem(0.01)
    extrapolated = 2 * fine[0] - coarse[0]
    se = math.hypot(2 * fine[1], coarse[1])
    reference = huxley_force_velocity(0.5)
    assert abs(extrapolated - reference) < 4 * se
    assert abs(fine[0] - reference) > 4 * fine[1]  # the dt bias is real: it had to be removed


@pytest.mark.slow
def test_two_local_workers_give_the_serial_run(tmp_path):
    """Every point is a task of the scenario's text: on 2 Dask workers the tables are the
    serial run's, byte for byte (the isotonic clamps too)."""
    from hybridloop.cli.main import cli

    path = tmp_path / "s.toml"
    path.write_text(MAXWELL.replace('protocols = ["frequency-response"]',
                                    'protocols = ["force-stimulus", "frequency-response"]'))
    assert cli(["run", str(path), "--out", str(tmp_path / "serial"), "--quiet"]) == 0
    assert cli(["run", str(path), "--out", str(tmp_path / "dask"), "--quiet", "--workers", "2",
                "--threads", "1"]) == 0
    for name in ("force_stimulus.csv", "frequency_response.csv"):
        serial = (tmp_path / "serial" / "tables" / name).read_bytes()
        assert serial == (tmp_path / "dask" / "tables" / name).read_bytes()
    path.write_text(MAXWELL_ISOTONIC)  # the force clamps: one task per load
    assert cli(["run", str(path), "--out", str(tmp_path / "serial_iso"), "--quiet"]) == 0
    assert cli(["run", str(path), "--out", str(tmp_path / "dask_iso"), "--quiet", "--workers",
                "2", "--threads", "1"]) == 0
    serial = (tmp_path / "serial_iso" / "tables" / "force_velocity.csv").read_bytes()
    assert serial == (tmp_path / "dask_iso" / "tables" / "force_velocity.csv").read_bytes()


@pytest.mark.slow
def test_monte_carlo_and_mean_field_agree_on_force_velocity_and_ktr_at_the_paper_eps():
    """At ε = 0.15 (state A) the Monte Carlo's Richardson extrapolation in dt (N = 20,000,
    4 replicas) lies within 4 standard errors of the mean field's ramp force and ktr."""
    from hybridloop.models.crossbridge import CrossbridgeModel, CrossbridgeParams

    ramp = dict(settle=0.0, ramp=8.0, average=4.0)
    ktr = dict(settle=0.0, duration=0.5, hold=2.0, redevelop=15.0)

    def replicas(dt):
        model = CrossbridgeModel(CrossbridgeParams(n=20000, initial="equilibrated",
                                                   equilibrate=40.0))
        f = [ramp_force(model, 0.15, 0.0, 0.4, dt=dt, seed=s, **ramp) for s in range(4)]
        k = [release_restretch(model, 0.15, 0.0, 2.0, dt=dt, seed=s, **ktr).ktr
             for s in range(4)]
        return np.array([f, k])

    coarse, fine = replicas(0.02), replicas(0.01)
    extrapolated = 2 * fine.mean(axis=1) - coarse.mean(axis=1)
    se = np.hypot(2 * fine.std(axis=1, ddof=1), coarse.std(axis=1, ddof=1)) / 2
    mean_field = MeanfieldModel(MeanfieldParams(), engine="numpy")
    reference = np.array([
        ramp_force(mean_field, 0.15, 0.0, 0.4, dt=0.1, **ramp),
        release_restretch(mean_field, 0.15, 0.0, 2.0, dt=0.1, **ktr).ktr])
    assert np.all(np.abs(extrapolated - reference) < 4 * se), (extrapolated, reference, se)


def test_a_force_that_returns_within_a_sample_has_no_ktr():
    tau = np.linspace(0.0, 1.0, 101)
    assert fit_redevelopment(tau, np.where(tau > 0, 1.0, 0.2)) is None
    assert fit_redevelopment(tau, 1.0 - 0.8 * np.exp(-3.0 * tau))[0] == pytest.approx(3.0)


def test_force_velocity_length_steps_and_ktr_figures_are_unclipped_with_units():
    from hybridloop.figures.characterize import (
        force_velocity_figure,
        ktr_figure,
        length_steps_figure,
    )
    from hybridloop.fitting.characterize import Redevelopment

    units = {"force": "k·d", "length": "d", "time": "1/k_a", "omega": "rad", "stimulus": "ε"}
    v = np.linspace(0.0, 2.0, 6)
    curve = HillHyperbola(0.35, 0.05, 1.0)
    figs = [force_velocity_figure("t", v, curve(v), None, curve, units),
            length_steps_figure("t", np.array([-0.5, 0.5]), np.array([0.2, 0.5]),
                                np.array([0.3, 0.4]), None, None, units)]
    t = np.linspace(0.0, 10.0, 201)
    force = np.where(t < 5, 0.35, 0.35 - 0.2 * np.exp(-(t - 5)))
    figs.append(ktr_figure("t", [Redevelopment(t, np.where(t < 5, -1.0, 0.0), force, 5.0, 1.0,
                                               0.35, 0.2)], units))
    clamps = force_velocity_figure("t", v, curve(v), np.full(6, 0.002), curve, units,
                                   velocity_sem=np.full(6, 0.05), isotonic=True)
    assert "isotonic clamps" in clamps.axes[0].get_legend_handles_labels()[1]
    figs.append(clamps)
    for fig in figs:
        assert_nothing_clipped(fig)
        for ax in fig.axes:
            if ax.get_ylabel():
                assert "(" in ax.get_ylabel() and ")" in ax.get_ylabel()
    assert "(d per 1/k_a)" in figs[0].axes[0].get_xlabel()
    assert "(1/k_a)" in figs[2].axes[1].get_xlabel()


# ------------------------------------------------------------------ isotonic force clamps

MAXWELL_ISOTONIC = MAXWELL.replace('"characterize_maxwell"', '"characterize_maxwell_iso"').replace(
    'protocols = ["frequency-response"]', 'protocols = ["force-velocity"]').replace(
    "settle = 10.0", "settle = 0.5\naverage = 0.5").replace(
    "frequency_response = { omegas = [0.1, 0.3, 1.0, 2.0, 4.0, 8.0, 16.0, 30.0] }",
    'force_velocity = { mode = "isotonic", loads = [1.0, 0.7, 0.4, 0.0], clamp = 2.0, '
    "average = 1.0 }") + "[run]\ndt = 0.01\n"


def test_maxwell_isotonic_creep_equals_its_closed_form(tmp_path):
    """Clamped at f·F0 from isometric (spring slack, F = F0), the Maxwell body's spring steps
    at once to carry (f − 1)F0, the length stepping by (f − 1)F0/k, and then holds while the
    dashpot creeps at (1 − f)F0/c: L(t) = (f − 1)F0/k − (1 − f)F0 t/c."""
    from hybridloop.fitting.isotonic import isotonic_release

    f0, k, c = 1.0, 2.0, 0.5
    out = run_scenario(_scenario(tmp_path, MAXWELL_ISOTONIC), tmp_path / "run")
    header, table = _table(out, "force_velocity.csv")
    assert header == ["velocity", "force", "power"]
    loads = np.array([1.0, 0.7, 0.4, 0.0])
    np.testing.assert_allclose(table[:, 0], (1 - loads) * f0 / c, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(table[:, 1], loads * f0, rtol=1e-9, atol=1e-12)
    metrics = json.loads((out / "summary.json").read_text())["metrics"]["force_velocity"]
    assert metrics["mode"] == "isotonic"
    assert metrics["hill_v_max"] == pytest.approx(f0 / c, rel=1e-3)  # F = F0 − c v: v(0)
    model = ViscoelasticModel(*[ViscoelasticState(f0, 0.0, (MaxwellArm(k, c),))] * 2)
    r = isotonic_release(model, 1.0, 0.3, 0.4, settle=0.5, average=0.5, clamp=2.0,
                         window=0.0, dt=0.01)
    creep = r.t > r.clamped_at  # (the sample at the onset is also the isometric end's)
    expected = 0.3 + (0.4 - 1) * f0 / k - (1 - 0.4) * f0 * (r.t[creep] - r.clamped_at) / c
    np.testing.assert_allclose(r.length[creep], expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(r.force[creep], 0.4 * f0, rtol=1e-9)


def test_hill_isotonic_velocity_inverts_its_own_force_velocity_function():
    """Clamped at a load, the Hill model shortens at the v with F(a, l, v) = load (Methods E)
    at the length it has reached; at the isometric load it does not move."""
    from hybridloop.fitting.isotonic import isotonic_release

    model = HillModel(HillState(1.0, 0.02), HillState(0.5, 0.04))
    for fraction in (1.0, 0.7, 0.3, 0.05):
        r = isotonic_release(model, 1.0, 1.0, fraction, settle=0.05, average=0.01,
                             clamp=0.02, window=0.0, dt=0.0005)
        assert r.isometric == pytest.approx(float(hill_force(1.0, 1.0, 0.0)), rel=1e-12)
        assert float(hill_force(1.0, r.length_read, -r.velocity)) == pytest.approx(
            fraction * r.isometric, rel=1e-9)
        assert (r.velocity > 0.1) == (fraction < 0.9)  # it shortens, except at F_iso
    assert r.length_read < 0.95  # it moved: the inversion was checked at a new length


def test_meanfield_isotonic_clamp_and_ramp_give_one_curve():
    """The mean field clamped at half its isometric force (ε = 0.15) shortens at the v whose
    constant-velocity ramp gives that force back (the steady states of both protocols are
    one state, the lattice being translation invariant), to 1e-6; from 5/k_a after the onset
    the clamp holds the force at the load to 1e-7."""
    from hybridloop.fitting.isotonic import isotonic_release

    model = MeanfieldModel(MeanfieldParams(), engine="numpy")
    r = isotonic_release(model, 0.15, 0.0, 0.5, settle=0.0, average=0.5, clamp=10.0,
                         window=0.0, dt=0.1)
    assert 0.5 < r.velocity < 2.0 and r.length_read < -5  # recentred the grid at least twice
    held = r.t > r.clamped_at + 5.0
    assert np.max(np.abs(r.force[held] - r.load)) < 1e-7 * r.load  # the deadbeat loop settled
    force = ramp_force(model, 0.15, 0.0, r.velocity, settle=0.0, ramp=8.0, average=0.0, dt=0.1)
    assert force == pytest.approx(r.load, rel=1e-6)


@pytest.mark.parametrize(("overrides", "words"), [
    (['model.type="sls"'], "not on 'sls': a solid's creep"),
    (["analysis.force_velocity.loads=[0.2, 0.5]"], "decreasing, distinct loads"),
    (["analysis.force_velocity.average=3.0"], "within the clamp"),
    (["analysis.force_velocity.loads=[1.5, 0.5]"], "<= 1"),
])
def test_bad_isotonic_settings_are_refused_in_one_line(tmp_path, overrides, words):
    with pytest.raises(ScenarioError, match=re.escape(words)) as err:
        text = MAXWELL_ISOTONIC
        if overrides[0].startswith("model.type"):
            text = text.replace('type = "maxwell"\nA = { force = 1.0, stiffness = 2.0, '
                                'viscosity = 0.5 }', 'type = "sls"')
            overrides = []
        _scenario(tmp_path, text, overrides)
    assert "analysis.force_velocity" in str(err.value) and "\n" not in str(err.value)


def _mc_against_mf(measure, mc_params, mf_reference, replicas=4):
    """Richardson extrapolation 2·m(dt = 0.01) − m(dt = 0.02) of the Monte Carlo's replica
    means (it is first order in dt), its standard error, and the mean field's value."""
    from hybridloop.models.crossbridge import CrossbridgeModel, CrossbridgeParams

    model = CrossbridgeModel(CrossbridgeParams(**mc_params))
    coarse, fine = (np.array([measure(model, dt, seed) for seed in range(replicas)])
                    for dt in (0.02, 0.01))
    extrapolated = 2 * fine.mean(axis=0) - coarse.mean(axis=0)
    se = np.hypot(2 * fine.std(axis=0, ddof=1), coarse.std(axis=0, ddof=1)) / math.sqrt(
        replicas)
    mean_field = MeanfieldModel(MeanfieldParams(), engine="numpy")
    return extrapolated, se, np.atleast_1d(mf_reference(mean_field))


@pytest.mark.slow
def test_monte_carlo_and_mean_field_agree_on_force_velocity_and_ktr_at_eps_e_minus_5():
    """At the paper's low level ε = e^−5 (state B) the Monte Carlo (N = 10,000, 4 replicas,
    equilibrated for 150/k_a: nucleation at rate ε per site is slow) extrapolated in dt lies
    within 4 standard errors of the mean field on the ramp force (v = 0.2, a 16/k_a ramp:
    the low state reaches its steady shortening slowly) and on ktr (a 30/k_a record)."""
    eps = math.exp(-5)
    ramp = dict(settle=0.0, ramp=16.0, average=4.0)
    ktr = dict(settle=0.0, duration=0.5, hold=2.0, redevelop=30.0)

    def measure(model, dt, seed):
        return (ramp_force(model, eps, 0.0, 0.2, dt=dt, seed=seed, **ramp),
                release_restretch(model, eps, 0.0, 2.0, dt=dt, seed=seed, **ktr).ktr)

    def reference(model):
        return (ramp_force(model, eps, 0.0, 0.2, dt=0.1, **ramp),
                release_restretch(model, eps, 0.0, 2.0, dt=0.1, **ktr).ktr)

    mc, se, mf = _mc_against_mf(measure, dict(n=10000, initial="equilibrated",
                                              equilibrate=150.0), reference)
    assert np.all(np.abs(mc - mf) < 4 * se), (mc, mf, se)


@pytest.mark.slow
@pytest.mark.parametrize(("eps", "clamp", "equilibrate"), [(0.15, 8.0, 40.0),
                                                            (math.exp(-5), 12.0, 150.0)])
def test_monte_carlo_isotonic_clamp_agrees_with_the_mean_field(eps, clamp, equilibrate):
    """Clamped at half its isometric force, the Monte Carlo (N = 10,000, 4 replicas)
    shortens, extrapolated in dt, within 4 standard errors of the mean field's velocity (both
    read over the clamp's last 4/k_a, after the transient: 8/k_a clamps at ε = 0.15, 12/k_a
    at e^−5, where the low state settles more slowly), at both of the paper's levels; its
    clamp holds the mean force at the load to 0.2 %."""
    from hybridloop.fitting.isotonic import isotonic_release

    clamp_args = dict(settle=0.0, average=2.0, clamp=clamp)

    def measure(model, dt, seed):
        r = isotonic_release(model, eps, 0.0, 0.5, window=4.0, dt=dt, seed=seed, **clamp_args)
        assert r.force_read == pytest.approx(r.load, rel=2e-3)
        return r.velocity

    def reference(model):
        return isotonic_release(model, eps, 0.0, 0.5, window=4.0, dt=0.1,
                                **clamp_args).velocity

    mc, se, mf = _mc_against_mf(measure, dict(n=10000, initial="equilibrated",
                                              equilibrate=equilibrate), reference)
    assert np.all(np.abs(mc - mf) < 4 * se), (mc, mf, se)

