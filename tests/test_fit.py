"""The `fit` analysis (``fitting/calibrate.py``, ``workflows/fit.py``): hidden parameters
recovered from closed forms and from a model's own loops, errors that cover the truth,
undetermined directions named, bad input refused in one line.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from helpers.figure_checks import assert_checklist

from hybridloop.cli.main import cli
from hybridloop.fitting.calibrate import Parameter, calibrate
from hybridloop.scenario.load import load_scenario
from hybridloop.workflows.fit import (
    model_targets,
    run_batch_protocols,
    run_protocol,
    write_targets,
)
from hybridloop.workflows.runner import run_scenario

ROOT = Path(__file__).resolve().parents[1]

# A Maxwell body held in state A (constant stimulus 1) under L = sin t: its periodic force is
# F = F0 + E′ sin t + E″ cos t (module docstring of models/viscoelastic.py). 3 cycles, the
# last compared: the transient decays as exp(−(k/c)·t), below 1e-15 after two cycles here.
# dt = 2π/640, so the targets' samples (every 5 steps) are steps of the run: the model's force
# is interpolated linearly onto the target's times, an O(dt²) error between steps.
MAXWELL = """
name = "fit_maxwell"
[model]
type = "maxwell"
A = {{ force = 1.0, stiffness = 1.0, viscosity = 0.5 }}
[length]
type = "sine"
amplitude = 1.0
omega = 1.0
[stimulus]
type = "constant"
value = 1.0
[run]
dt = 0.009817477042468103
cycles = 3
[analysis]
type = "fit"
cycles = 1
[analysis.parameters]
{parameters}
[[analysis.targets]]
file = "loop.csv"
"""
K_C = '''"model.A.stiffness" = { start = 1.0, min = 0.1, max = 10.0 }
"model.A.viscosity" = { start = 0.5, min = 0.05, max = 5.0 }'''


def _write(folder: Path, text: str) -> Path:
    path = folder / "fit.toml"
    path.write_text(text)
    return path


def _summary(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())


# ------------------------------------------------------------------ the optimiser alone


def test_linear_least_squares_errors_are_the_closed_form():
    """r = Aθ − y: the optimum is the normal equations' solution and the errors are
    s²(AᵀA)⁻¹ with s² = ‖r‖²/(n − p), exactly (one unbounded-sign parameter, one log)."""
    rng = np.random.default_rng(3)
    A = np.column_stack([np.ones(40), np.linspace(0.0, 2.0, 40)])
    y = A @ np.array([-0.4, 1.7]) + 0.05 * rng.standard_normal(40)

    def residuals(X):
        return X @ A.T - y[None, :]

    params = [Parameter("a", 0.0, -2.0, 2.0), Parameter("b", 1.0, 0.1, 10.0)]
    result = calibrate(residuals, params)
    theta, *_ = np.linalg.lstsq(A, y, rcond=None)
    r = A @ theta - y
    cov = (r @ r) / (40 - 2) * np.linalg.inv(A.T @ A)
    assert np.allclose([e.value for e in result.parameters], theta, rtol=1e-7, atol=1e-9)
    assert np.allclose([e.stderr for e in result.parameters], np.sqrt(np.diag(cov)),
                       rtol=1e-4)
    assert result.parameters[1].ci95[0] < theta[1] < result.parameters[1].ci95[1]
    assert result.correlation[0, 1] == pytest.approx(cov[0, 1] / math.sqrt(cov[0, 0]
                                                                           * cov[1, 1]),
                                                     rel=1e-4)
    assert result.undetermined == [] and result.converged
    assert not any(e.at_bound for e in result.parameters)


def test_an_exact_trade_off_is_named_and_gets_no_interval():
    """r depends on a + b only: one singular value is zero, its direction mixes a and b
    equally, neither gets an interval; c, which the data determine, keeps its own."""
    t = np.linspace(0.0, 1.0, 30)

    def residuals(X):
        return np.array([(x[0] + x[1]) * t + x[2] * t**2 - (1.0 * t + 0.5 * t**2)
                         for x in X])

    params = [Parameter("a", 0.2, -3.0, 3.0), Parameter("b", 0.1, -3.0, 3.0),
              Parameter("c", 0.0, -3.0, 3.0)]
    result = calibrate(residuals, params)
    assert len(result.undetermined) == 1
    d = result.undetermined[0].components
    assert abs(abs(d["a"]) - math.sqrt(0.5)) < 1e-4 and d["a"] * d["b"] < 0
    assert abs(d["c"]) < 1e-4
    a, b, c = result.parameters
    assert not a.determined and not b.determined and a.stderr is None and a.ci95 is None
    assert c.determined and c.value == pytest.approx(0.5, abs=1e-8)
    assert result.correlation is None


def test_a_value_on_its_bound_is_marked():
    def residuals(X):
        return X - 5.0  # the optimum 5 lies beyond the bound 2

    result = calibrate(residuals, [Parameter("a", 1.0, 0.5, 2.0)])
    assert result.parameters[0].value == pytest.approx(2.0)
    assert result.parameters[0].at_bound


def test_multi_start_finds_the_deeper_minimum():
    """Two minima (θ = 1 shallow, θ = 4 exact); from θ = 0.9 one start stays in the shallow
    one, a Latin hypercube of 6 starts over [0.5, 6] finds the exact one."""
    def residuals(X):
        x = X[:, :1]
        return np.hstack([(x - 1.0) * (x - 4.0), 0.3 * (x - 4.0) * np.ones_like(x)])

    params = [Parameter("x", 0.9, 0.5, 6.0)]
    one = calibrate(residuals, params)
    many = calibrate(residuals, params, starts=6, seed=1)
    assert one.parameters[0].value == pytest.approx(1.0, abs=0.2)
    assert many.parameters[0].value == pytest.approx(4.0, abs=1e-6)
    assert len(many.start_costs) == 6 and many.cost == min(many.start_costs)


# ------------------------------------------------------------------ models


@pytest.mark.slow  # 8-27 s on 2 loaded cores (Taichi compilation included)
def test_maxwell_stiffness_and_viscosity_from_the_closed_form(tmp_path, figures):
    k, c, f0 = 2.3, 0.8, 1.0
    tau = c / k
    storage, loss = k * tau**2 / (1 + tau**2), k * tau / (1 + tau**2)
    t = 2 * np.pi * np.arange(128) / 128
    force = f0 + storage * np.sin(t) + loss * np.cos(t)
    write_targets(tmp_path, [("loop.csv", t, force)])
    scenario = load_scenario(_write(tmp_path, MAXWELL.format(parameters=K_C)))
    out = run_scenario(scenario, tmp_path / "run")
    fit = _summary(out)["metrics"]["fit"]
    values = {key: p["value"] for key, p in fit["parameters"].items()}
    assert values["model.A.stiffness"] == pytest.approx(k, rel=1e-6)
    assert values["model.A.viscosity"] == pytest.approx(c, rel=1e-6)
    assert fit["converged"] and fit["undetermined"] == []
    assert set(fit) >= {"parameters", "cost", "evaluations", "converged", "correlation",
                        "singular_values"}
    rows = (out / "tables" / "fit_parameters.csv").read_text().splitlines()
    assert rows[0].startswith("key,start,min,max,value,stderr,ci95_lo,ci95_hi,at_bound")
    history = list(csv.DictReader((out / "tables" / "fit_history.csv").open()))
    # the optimum is one of the iterates the history records, with the reported cost
    iterates = [float(row["cost"]) for row in history if row["kind"] == "iterate"]
    assert min(iterates) == pytest.approx(fit["cost"], rel=1e-9)
    for name in ("fit", "fit_correlation"):
        assert_checklist(figures[name])


@pytest.mark.slow  # 8-27 s on 2 loaded cores (Taichi compilation included)
def test_a_net_work_target_alone_gives_the_viscosity(tmp_path):
    """W = −∮F dL = −π·E″ for L = sin t; with k = 1, E″ = τ/(1 + τ²), τ = c, one-to-one on
    c ≤ 1. One residual for one parameter: no s², so no interval."""
    c = 0.8
    work = -math.pi * c / (1 + c**2)
    text = MAXWELL.format(parameters='"model.A.viscosity" = { start = 0.3, min = 0.05, '
                          'max = 1.0 }').replace('file = "loop.csv"', f"work = {work!r}")
    out = run_scenario(load_scenario(_write(tmp_path, text)), tmp_path / "run")
    fit = _summary(out)["metrics"]["fit"]
    assert fit["parameters"]["model.A.viscosity"]["value"] == pytest.approx(c, rel=1e-3)
    assert fit["parameters"]["model.A.viscosity"]["stderr"] is None
    assert fit["residual_variance"] is None


@pytest.mark.slow  # 8-27 s on 2 loaded cores (Taichi compilation included)
def test_the_batch_runs_each_protocol_as_simulate_does(tmp_path):
    """Maxwell under a pulse train: the batched rows equal one simulate per protocol."""
    text = MAXWELL.format(parameters=K_C).replace(
        'type = "constant"\nvalue = 1.0', 'type = "pulse-train"\non = 30.0\noff = 225.0')
    scenario = load_scenario(_write(tmp_path, text))
    sets = [scenario.replace(**{"model.A.stiffness": k, "stimulus.on": on})
            for k, on in ((1.0, 30.0), (1.7, 30.0), (1.0, 90.0))]
    batched = run_batch_protocols(sets)
    for sc, b in zip(sets, batched, strict=True):
        one = run_protocol(sc)
        assert np.array_equal(one.t, b.t)
        assert np.max(np.abs(one.force - b.force)) <= 1e-12


@pytest.mark.slow  # 8-27 s on 2 loaded cores (Taichi compilation included)
def test_holdout_beside_the_splice_of_the_calibrated_model(tmp_path):
    """Maxwell with projection jumps: its periodic orbit is the instantaneous splice of its
    basis loops (examples/workmap_maxwell), so the held-out pulse's model prediction and
    the splice's agree with the target, and with each other, to the fit's accuracy."""
    text = MAXWELL.format(parameters=K_C).replace(
        'type = "constant"\nvalue = 1.0', 'type = "pulse-train"\non = 30.0\noff = 225.0'
    ).replace('type = "maxwell"', 'type = "maxwell"\njump = "projection"') + (
        '[[analysis.holdout]]\nfile = "held.csv"\n'
        'set = { "stimulus.on" = 90.0, "stimulus.off" = 300.0 }\n')
    scenario = load_scenario(_write(tmp_path, text))
    hidden = {"model.A.stiffness": 2.0, "model.A.viscosity": 0.7}
    for group in ("targets", "holdout"):
        write_targets(tmp_path, model_targets(scenario, hidden, group=group, samples=128))
    summary = _summary(run_scenario(scenario, tmp_path / "run"))
    held = next(c for c in summary["comparisons"] if c["role"] == "holdout")
    assert held["pearson_r"] > 1 - 1e-9
    assert held["net_work_predicted"] == pytest.approx(held["net_work_reference"], rel=1e-6)
    assert held["splice_pearson_r"] > 0.999
    assert held["splice_net_work"] == pytest.approx(held["net_work_reference"], rel=1e-3)


HILL = """
name = "fit_hill"
[model]
type = "hill"
dynamics = "first-order"
jump = "identity"
A = {{ activation = 1.0, tau = 0.02 }}
B = {{ activation = 0.5, tau = 0.02 }}
[length]
type = "sine"
amplitude = 0.15
omega = 4.71238898038469
offset = 1.0
[stimulus]
type = "pulse-train"
on = 30.0
off = 200.0
[run]
dt = 0.002
cycles = 2
[analysis]
type = "fit"
cycles = 1
[analysis.parameters]
"model.A.tau" = {{ start = 0.02, min = 0.002, max = 0.2 }}
"model.B.tau" = {{ start = 0.02, min = 0.002, max = 0.2 }}
[[analysis.targets]]
file = "on30.csv"
[[analysis.targets]]
file = "on120.csv"
set = {{ "stimulus.on" = 120.0, "stimulus.off" = 300.0 }}
"""


@pytest.mark.slow  # 8-27 s on 2 loaded cores (Taichi compilation included)
def test_hill_activation_time_constants_from_its_own_loops(tmp_path):
    scenario = load_scenario(_write(tmp_path, HILL.format()))
    hidden = {"model.A.tau": 0.035, "model.B.tau": 0.012}
    write_targets(tmp_path, model_targets(scenario, hidden, samples=64))
    fit = _summary(run_scenario(scenario, tmp_path / "run"))["metrics"]["fit"]
    for key, value in hidden.items():
        assert fit["parameters"][key]["value"] == pytest.approx(value, rel=1e-5)


SLS_TRADE_OFF = """
name = "fit_sls"
[model]
type = "sls"
A = {{ force = 1.0, stiffness = 0.5, arm_stiffness = [1.0], arm_viscosity = [1.0] }}
[length]
type = "sine"
[stimulus]
type = "constant"
value = 1.0
[run]
dt = 0.01
cycles = 3
[analysis]
type = "fit"
cycles = 1
max_evaluations = 12  # the search along the undetermined direction ends nowhere
[analysis.parameters]
"model.A.force" = {{ start = 1.0, min = 0.2, max = 5.0 }}
"model.A.neutral_length" = {{ start = 0.0, min = -1.0, max = 1.0 }}
[[analysis.targets]]
file = "loop.csv"
"""


def test_a_trade_off_of_one_loop_is_detected(tmp_path):
    """F = F0 + k∞(L − L0) + arm: F0 and L0 enter only as F0 − k∞·L0, so one loop cannot
    tell them apart; the fit says so (direction, no intervals) instead of inventing errors."""
    scenario = load_scenario(_write(tmp_path, SLS_TRADE_OFF.format()))
    write_targets(tmp_path, model_targets(scenario, {"model.A.force": 1.4,
                                                     "model.A.neutral_length": 0.2},
                                          samples=64))
    out = run_scenario(scenario, tmp_path / "run")
    fit = _summary(out)["metrics"]["fit"]
    assert len(fit["undetermined"]) == 1
    direction = fit["undetermined"][0]["direction"]
    assert abs(direction["model.A.force"]) > 0.1 and abs(direction["model.A.neutral_length"]) > 0.1
    assert all(p["stderr"] is None and p["ci95"] is None for p in fit["parameters"].values())
    assert fit["correlation"] is None
    v = {k: p["value"] for k, p in fit["parameters"].items()}
    assert v["model.A.force"] - 0.5 * v["model.A.neutral_length"] == pytest.approx(1.3,
                                                                                 rel=1e-6)
    assert "false" in (out / "tables" / "fit_parameters.csv").read_text().split()[1]


# ------------------------------------------------------------------ the mean field

MEANFIELD = (ROOT / "scenarios" / "examples" / "fit_meanfield.toml").read_text()


def _meanfield(tmp_path: Path, *, cycles: int, holdout: bool) -> Path:
    """The shipped example in tmp_path, shortened to ``cycles`` run cycles (1 compared)."""
    text = MEANFIELD.replace("cycles = 3", f"cycles = {cycles}").replace(
        "type = \"fit\"\ncycles = 2", "type = \"fit\"\ncycles = 1")
    text = text.replace("fit_meanfield/", "")
    if not holdout:
        text = text[:text.index("[[analysis.holdout]]")]
    return _write(tmp_path, text)


@pytest.mark.slow
def test_meanfield_E_K_from_two_timings_noise_free(tmp_path):
    """Two stimulus timings, no noise: E and K within 1 % (here far closer)."""
    scenario = load_scenario(_meanfield(tmp_path, cycles=2, holdout=True))
    hidden = {"model.E": 1.2, "model.K": 0.3}
    for group in ("targets", "holdout"):
        write_targets(tmp_path, model_targets(scenario, hidden, group=group, samples=32))
    out = run_scenario(scenario, tmp_path / "run")
    summary = _summary(out)
    fit = summary["metrics"]["fit"]
    for key, value in hidden.items():
        assert fit["parameters"][key]["value"] == pytest.approx(value, rel=1e-5)
    held = [c for c in summary["comparisons"] if c["role"] == "holdout"]
    assert len(held) == 1 and held[0]["pearson_r"] > 1 - 1e-9
    assert held[0]["net_work_predicted"] == pytest.approx(held[0]["net_work_reference"],
                                                          rel=1e-6)


@pytest.mark.slow
def test_meanfield_intervals_cover_the_truth_at_about_the_nominal_rate(tmp_path):
    """Noise of s.d. 0.005 k·d, 6 seeds × 2 parameters = 12 intervals: at a true 95 %
    coverage the count inside is ≥ 10 with probability 0.98 (binomial(12, 0.95)); the
    binomial s.e. of a coverage rate from 12 intervals is ±0.063. The fits start at the
    truth (what is tested is the interval, not the search)."""
    scenario = load_scenario(_meanfield(tmp_path, cycles=2, holdout=False))
    hidden = {"model.E": 1.2, "model.K": 0.3}
    scenario = scenario.replace(**{"analysis.parameters": {
        "model.E": {"start": 1.2, "min": 0.3, "max": 4.0},
        "model.K": {"start": 0.3, "min": 0.05, "max": 1.0}}})
    clean = model_targets(scenario, hidden, samples=32)
    inside = 0
    for seed in range(6):
        rng = np.random.default_rng(100 + seed)
        write_targets(tmp_path, [(n, t, f + 0.005 * rng.standard_normal(f.size))
                                 for n, t, f in clean])
        fit = _summary(run_scenario(scenario, tmp_path / f"run{seed}"))["metrics"]["fit"]
        for key, value in hidden.items():
            lo, hi = fit["parameters"][key]["ci95"]
            inside += lo <= value <= hi
    assert inside >= 10


# ------------------------------------------------------------------ bad input


def test_a_target_without_force_is_one_line_from_run(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    path = _write(tmp_path, MAXWELL.format(parameters=K_C))
    (tmp_path / "loop.csv").write_text("t,tension\n0,1\n0.1,2\n0.2,3\n")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    status = cli(["run", str(path), "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1
    assert "loop.csv:1: expected a column 'force'" in err[0]
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_target_times_beyond_the_compared_cycles_are_refused(tmp_path):
    from hybridloop.core.errors import DataFileError

    path = _write(tmp_path, MAXWELL.format(parameters=K_C))
    (tmp_path / "loop.csv").write_text("t,force\n0,1\n5,2\n10,3\n")
    with pytest.raises(DataFileError, match=r"outside the compared cycles \[0, 6\.28"):
        run_scenario(load_scenario(path), tmp_path / "run")
    assert not (tmp_path / "run").exists()


MONTE_CARLO = """
name = "fit_mc"
seed = 3
[model]
type = "crossbridge"
n = 2000
[length]
type = "sine"
omega = 0.15707963267948966
[stimulus]
type = "pulse-train"
high = 0.15
low = 0.006737946999085467
on = 45.0
off = 180.0
[run]
cycles = 2
[analysis]
type = "fit"
cycles = 1
max_evaluations = 6
[analysis.parameters]
"model.K" = { start = 0.2, min = 0.05, max = 1.0 }
[[analysis.targets]]
file = "loop.csv"
"""


@pytest.mark.slow
def test_monte_carlo_fit_with_common_random_numbers(tmp_path):
    """The Monte Carlo (N = 2,000, the smallest that keeps K's error a few per cent) fitted
    to its own loop of another seed: every parameter vector runs with the scenario's seed,
    so the Jacobian's differences are K's effect, and K comes within 10 % of the hidden value
    (measured: 0.3068 ± 0.0017). Its interval is not tested: the Monte Carlo's force noise is
    correlated in time over many samples, so s²(JᵀJ)⁻¹, which assumes independent residuals,
    is too narrow (docs/fit.md)."""
    scenario = load_scenario(_write(tmp_path, MONTE_CARLO))
    write_targets(tmp_path, model_targets(scenario, {"model.K": 0.3, "seed": 11},
                                          samples=64))
    a, b = (run_protocol(scenario.replace(**{"model.K": 0.25})) for _ in range(2))
    assert np.array_equal(a.force, b.force)  # one seed: the same draws every time
    fit = _summary(run_scenario(scenario, tmp_path / "run"))["metrics"]["fit"]
    k = fit["parameters"]["model.K"]
    assert abs(k["value"] - 0.3) < 0.03 and k["stderr"] > 0


@pytest.mark.slow  # 12 s on 2 loaded cores: the checklist lays each figure out
def test_the_figures_meet_the_checklist_with_and_without_a_null_direction():
    from hybridloop.figures.fit import correlation_figure, fit_figure

    t = np.linspace(0.0, 1.0, 30)

    def trade_off(X):
        return np.array([(x[0] + x[1]) * t - t for x in X])

    def fine(X):
        return np.array([x[0] * t + x[1] * t**2 - t for x in X])

    params = [Parameter("model.A.force", 0.5, 0.1, 3.0), Parameter("model.B.force", 0.2,
                                                                    0.1, 3.0)]
    for residuals, undetermined in ((trade_off, True), (fine, False)):
        result = calibrate(residuals, params)
        assert bool(result.undetermined) == undetermined
        assert_checklist(correlation_figure("x", result))
    phase = np.linspace(0.0, 2 * np.pi, 64, endpoint=False)
    curves = [(f"loop{k}", phase, np.sin(phase + k), np.sin(phase + k) + 0.01,
               "target" if k < 2 else "holdout") for k in range(3)]
    units = {"force": "model force", "time": "model time"}
    fig = fit_figure("x", curves, units)
    assert_checklist(fig)
    # per protocol: target and model above, the residual and its zero line below
    assert sum(len(ax.lines) for ax in fig.axes) == 3 * 4


# ------------------------------------------------------------------ recordings, isometric, units


def _recording(scenario, values: dict, per_cycle: int = 64) -> str:
    """A recording of the model itself (hidden ``values``) under the scenario's sine and
    pulse train, run.cycles cycles from t = 0: columns time (ms, i.e. the model's time
    unit taken as 1 s), length, force and the 0/1 stimulus channel, repr precision."""
    sc = scenario.replace(**values)
    length, stim = sc.length_protocol(), sc.stimulus_protocol()
    cycles = sc["run"]["cycles"]
    trace = sc.model().simulate(length, stim, t_stop=cycles * length.period,
                                dt=sc["run"]["dt"], seed=sc.seed)
    t = length.period * np.arange(cycles * per_cycle + 1) / per_cycle
    force = np.interp(t, trace.t, trace.force)
    on = (stim(t) == stim.high).astype(int)
    rows = [f"{1e3 * a!r},{b!r},{c!r},{d}" for a, b, c, d in
            zip(t.tolist(), length(t).tolist(), force.tolist(), on.tolist(), strict=True)]
    return "\n".join(["time,length,force,stimulus", *rows]) + "\n"


@pytest.mark.slow  # ~1 min on 2 loaded cores: a recording runs the mean field's numpy engine
def test_a_recording_of_the_mean_field_gives_back_its_E_and_K(tmp_path):
    """The experimenter's case: a recording (time in ms, length, force, stimulus) of the
    model itself with hidden E = 1.2, K = 0.3 under the pulse at (45°, 180°); the model runs
    the recording's own sampled length and stimulus, compared over its kept cycle 2.
    Noise free: both within 1 %. One loop determines both (docs/fit.md) and keeps the test
    short: a sampled length runs the mean field's numpy engine, ~5 s a run. At 64 samples
    a cycle the pulse's edges fall on samples, so the recorded stimulus is the pulse train
    and only the length's linear interpolation differs from the sine (O(1e-5) in force)."""
    text = _meanfield(tmp_path, cycles=2, holdout=False).read_text()
    scenario = load_scenario(_write(tmp_path, text))
    hidden = {"model.E": 1.2, "model.K": 0.3}
    (tmp_path / "rec_45.csv").write_text(_recording(scenario, hidden))
    body = text[:text.index("[[analysis.targets]]")] + (
        '[[analysis.targets]]\nfile = "rec_45.csv"\nkeep = "2"\nunits = { time = "ms" }\n')
    out = run_scenario(load_scenario(_write(tmp_path, body)), tmp_path / "run")
    summary = _summary(out)
    fit = summary["metrics"]["fit"]
    for key, value in hidden.items():
        assert fit["parameters"][key]["value"] == pytest.approx(value, rel=1e-2)
    (comparison,) = summary["comparisons"]
    assert comparison["pearson_r"] > 0.9999
    assert comparison["net_work_predicted"] == pytest.approx(
        comparison["net_work_reference"], rel=1e-2)


@pytest.mark.slow  # 8-27 s on 2 loaded cores (Taichi compilation included)
def test_an_isometric_target_gives_the_maxwell_force(tmp_path):
    """A Maxwell body held at constant length relaxes to its state's force F0 (the
    dashpot's force decays as exp(−(k/c)t)): an isometric target of 1.7 fits F0 = 1.7."""
    text = MAXWELL.format(parameters='"model.A.force" = { start = 1.0, min = 0.1, '
                          'max = 5.0 }').replace('file = "loop.csv"', "isometric = 1.7")
    summary = _summary(run_scenario(load_scenario(_write(tmp_path, text)), tmp_path / "run"))
    assert summary["metrics"]["fit"]["parameters"]["model.A.force"]["value"] == \
        pytest.approx(1.7, rel=1e-6)
    (comparison,) = summary["comparisons"]
    assert comparison["isometric_predicted"] == pytest.approx(1.7, rel=1e-6)


@pytest.mark.slow  # 10-55 s: the mean field's isometric run, Taichi compilation included
def test_the_mean_field_isometric_force_at_full_coupling(tmp_path):
    """At ε = 1 the mean field's steady isometric force is 0.35686 k·d (docs/meanfield.md),
    what an isometric target compares with."""
    from hybridloop.workflows.fit import run_isometric

    scenario = load_scenario(_meanfield(tmp_path, cycles=3, holdout=False))
    response = run_isometric(scenario.replace(**{"stimulus.high": 1.0}))
    assert response.force[0] == pytest.approx(0.35686, abs=2e-5)


@pytest.mark.slow  # 8-27 s on 2 loaded cores (Taichi compilation included)
def test_target_units_are_converted_to_the_model_units(tmp_path):
    """The Maxwell closed-form loop written with t in ms and force in mN, the model's units
    taken as 1 s and (scale) 1 mN: read back, the fit recovers k and c as from model
    units; a force in N with scale 1 mN is 1000 times larger."""
    k, c, f0 = 2.3, 0.8, 1.0
    tau = c / k
    storage, loss = k * tau**2 / (1 + tau**2), k * tau / (1 + tau**2)
    t = 2 * np.pi * np.arange(128) / 128
    force = f0 + storage * np.sin(t) + loss * np.cos(t)
    write_targets(tmp_path, [("loop.csv", 1e3 * t, force)])
    text = MAXWELL.format(parameters=K_C).replace(
        'file = "loop.csv"', 'file = "loop.csv"\nunits = { time = "ms", force = "mN" }\n'
        'scale = { force = 1e-3 }')
    fit = _summary(run_scenario(load_scenario(_write(tmp_path, text)),
                                tmp_path / "run"))["metrics"]["fit"]
    assert fit["parameters"]["model.A.stiffness"]["value"] == pytest.approx(k, rel=1e-6)
    assert fit["parameters"]["model.A.viscosity"]["value"] == pytest.approx(c, rel=1e-6)
    from hybridloop.fitting.targets import load_target

    item = {"units": {"time": "ms", "force": "N"}, "scale": {"force": 1e-3}}
    t_read, f_read = load_target(tmp_path / "loop.csv", item)
    np.testing.assert_allclose(t_read, t, rtol=1e-15)
    np.testing.assert_allclose(f_read, 1e3 * force, rtol=1e-15)


def test_a_recording_on_a_switched_model_is_refused(tmp_path):
    """A recording's sampled stimulus cannot drive a switched system: one line naming the
    model type, from the schema's check (a .ddf or a target with kept cycles)."""
    from hybridloop.core.errors import ScenarioError

    text = MAXWELL.format(parameters=K_C).replace('file = "loop.csv"',
                                                  'file = "loop.csv"\nkeep = "2"')
    with pytest.raises(ScenarioError, match="the model type 'maxwell' cannot run a "
                       "recording's sampled length and stimulus"):
        load_scenario(_write(tmp_path, text))


def test_a_csv_recording_on_a_switched_model_is_one_line_from_run(tmp_path, monkeypatch,
                                                                  capsys):
    """A CSV whose header names a length column is a recording: on a Maxwell body the run
    refuses it in one line naming the model type, and writes nothing."""
    monkeypatch.chdir(tmp_path)
    path = _write(tmp_path, MAXWELL.format(parameters=K_C))
    (tmp_path / "loop.csv").write_text("time,length,force\n0,0,1\n0.1,0.1,2\n0.2,0.2,3\n")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    status = cli(["run", str(path), "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1
    assert "the model type 'maxwell' cannot run a recording's sampled length" in err[0]
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_a_recording_is_read_in_its_units_and_cut_into_its_kept_cycles(tmp_path):
    """A CSV recording (time, length in mm, force in mN, stimulus) of 3 cycles of 64
    samples: named units become SI (mm → 1e-3), a scale of 1 mm per model unit gives the
    file's numbers back; keep = "2" keeps the second sine cycle only, 64 samples long, and
    the stimulus channel is read as written."""
    from hybridloop.fitting.targets import is_recording, load_target

    period = 40.0
    t = period * np.arange(3 * 64 + 1) / 64
    length = 2.0 + np.sin(2 * np.pi * t / period)
    force = 0.3 + 0.1 * np.cos(2 * np.pi * t / period)
    on = ((t % period) < period / 4).astype(int)
    path = tmp_path / "rec.csv"
    path.write_text("time,length,force,stimulus\n" + "".join(
        f"{a!r},{b!r},{c!r},{d}\n" for a, b, c, d in zip(
            t.tolist(), length.tolist(), force.tolist(), on.tolist(), strict=True)))
    assert is_recording(path)
    si = load_target(path, {"units": {"length": "mm", "force": "mN"}, "keep": "2"})
    np.testing.assert_allclose(si.length, 1e-3 * length, rtol=1e-15)
    np.testing.assert_allclose(si.force, 1e-3 * force, rtol=1e-15)
    assert len(si.cycles) == 1 and si.cycles[0][1] - si.cycles[0][0] == 64
    assert period <= si.time[si.cycles[0][0]] <= period * (1 + 1 / 64)
    scaled = load_target(path, {"units": {"time": "ms", "length": "mm"},
                                "scale": {"time": 1e-3, "length": 1e-3}})
    np.testing.assert_allclose(scaled.time, t, rtol=1e-14)
    np.testing.assert_allclose(scaled.length, length, rtol=1e-15)
    np.testing.assert_array_equal(scaled.stimulus, on)
    assert len(scaled.cycles) == 3
