"""Leave-one-out basis-loop fits (Methods C): exact recovery, statistical recovery, options,
baselines, shape placement, and the two shipped data scenarios end to end."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from hybridloop import load_scenario, run_scenario
from hybridloop.core.work import net_work
from hybridloop.fitting import loo
from hybridloop.fitting.twitch import Twitch, activations
from hybridloop.workflows.leave_one_out import build_loopset, options_from

ROOT = Path(__file__).resolve().parents[1]
SYNTHETIC = ROOT / "scenarios" / "paper" / "fig5_sculpin_synthetic.toml"
DURATION = ROOT / "scenarios" / "examples" / "workloopR_duration.toml"


def _set(*overrides: str):
    scenario = load_scenario(SYNTHETIC, list(overrides))
    data, meta = build_loopset(scenario)
    return scenario, data, meta


def test_noise_free_set_is_recovered_exactly_by_every_fold():
    scenario, data, meta = _set("data.noise=0.0")
    folds = loo.leave_one_out(data, options_from(scenario["analysis"]))
    for fold in folds:
        for name in ("F_A0", "E_storage_A1", "E_loss_A1"):
            assert fold.fit.params[name] == pytest.approx(meta["truth"][name], rel=1e-9)
        assert fold.r == pytest.approx(1.0, abs=1e-12)
        assert fold.work_predicted == pytest.approx(fold.work_measured, rel=1e-9)


def test_noisy_set_recovers_the_basis_loop_within_its_standard_errors():
    """2 % noise per sample, 12 × 200 samples: the all-loop fit lies within 4 standard
    errors of the truth (probability of a false failure < 1e-4 per parameter) and the
    standard errors are small (< 1 % of each value)."""
    scenario, data, meta = _set()
    full = loo.fit(data, list(range(12)), options_from(scenario["analysis"]))
    for name in ("F_A0", "E_storage_A1", "E_loss_A1"):
        z = (full.params[name] - meta["truth"][name]) / full.stderr[name]
        assert abs(z) < 4.0, (name, z)
        assert full.stderr[name] < 0.01 * abs(meta["truth"][name])


def test_passive_loop_harmonics_delay_and_saturation_are_recovered():
    """Generate with the optional ingredients switched on, fit with the matching options."""
    scenario, data, _ = _set("data.noise=0.0", "data.passive_force=20.0",
                             "data.passive_storage=10.0", "data.passive_loss=-5.0")
    opts = dataclasses.replace(options_from(scenario["analysis"]), passive=True)
    full = loo.fit(data, list(range(12)), opts)
    for name, value in (("F_A0", 100.0), ("E_storage_A1", 60.0), ("E_loss_A1", 40.0),
                        ("F_B0", 20.0), ("E_storage_B1", 10.0), ("E_loss_B1", -5.0)):
        assert full.params[name] == pytest.approx(value, rel=1e-8, abs=1e-8)
    # an onset delay of 4 ms and a saturating summation λ = 2 (pattern set: 1..3 spikes)
    tw = data.twitch
    patterns = [lp.spikes[: 1 + i % 3] for i, lp in enumerate(data.loops)]
    acts = activations(tw, [p + 0.004 for p in patterns], data.period,
                       data.loops[0].phase / (2 * np.pi / data.period), data.method, 2.0)
    dl = data.loops[0].amplitude
    loops = tuple(dataclasses.replace(lp, spikes=p, force=a * (100 + dl * (
        60 * np.sin(lp.phase) + 40 * np.cos(lp.phase)))) for lp, p, a in zip(
        data.loops, patterns, acts, strict=True))
    shifted = dataclasses.replace(data, loops=loops)
    opts = loo.FitOptions(fit_delay=True, summation="saturating", saturation=1.0)
    fit = loo.fit(shifted, list(range(12)), opts)
    assert fit.params["delay"] == pytest.approx(0.004, abs=1e-6)
    assert fit.params["saturation"] == pytest.approx(2.0, rel=1e-4)
    assert fit.params["F_A0"] == pytest.approx(100.0, rel=1e-5)


def test_second_harmonic_is_recovered():
    scenario, data, _ = _set("data.noise=0.0")
    dl = data.loops[0].amplitude
    extra = dl * (15.0 * np.sin(2 * data.loops[0].phase) - 8.0 * np.cos(2 * data.loops[0].phase))
    full0 = loo.fit(data, list(range(12)), loo.FitOptions())
    loops = tuple(dataclasses.replace(lp, force=lp.force + a * extra)
                  for lp, a in zip(data.loops, full0.activation, strict=True))
    fit = loo.fit(dataclasses.replace(data, loops=loops), list(range(12)),
                  loo.FitOptions(harmonics=2))
    assert fit.params["E_storage_A2"] == pytest.approx(15.0, rel=1e-8)
    assert fit.params["E_loss_A2"] == pytest.approx(-8.0, rel=1e-8)


def test_the_naive_baselines_score_below_the_splice_on_the_sculpin_set():
    scenario, data, _ = _set()
    folds = loo.leave_one_out(data, options_from(scenario["analysis"]))
    r = np.array([f.r for f in folds])
    mean_r = np.array([f.baseline["mean"]["r"] for f in folds])
    shifted_r = np.array([f.baseline["shifted"]["r"] for f in folds])
    assert r.min() > 0.99 and mean_r.mean() < 0.2  # phase-blind averaging fails here
    assert np.all(r > shifted_r)  # shifting the other loops is close, but not the model


def test_half_activation_window():
    phase = 2 * np.pi * np.arange(360) / 360
    a = np.clip(np.sin(phase - 0.3), 0, None) ** 2  # max 1 at 0.3 + π/2
    phi_a, phi_b = loo.half_activation_window(phase, a)
    assert phi_a == pytest.approx(0.3 + np.pi / 4, abs=2e-3)
    assert phi_b == pytest.approx(0.3 + 3 * np.pi / 4, abs=2e-3)


def test_synthetic_scenario_end_to_end(tmp_path):
    folder = run_scenario(load_scenario(SYNTHETIC), tmp_path / "run")
    summary = json.loads((folder / "summary.json").read_text())
    assert len(summary["comparisons"]) == 12
    assert all(c["pearson_r"] > 0.99 for c in summary["comparisons"])
    metrics = summary["metrics"]
    assert all(abs(z) < 4 for z in metrics["recovery_z"].values())
    # shape space with F_B = 0: Δe′ = ΔL E′_A / F_A0 for every loop (0.5 mm · 60 / 100)
    for point in metrics["shape_space"]:
        assert point["de_storage"] == pytest.approx(0.3, rel=0.01)
        assert point["w_net"] == pytest.approx(
            (np.sin(np.radians(point["phi_a_deg"])) - np.sin(np.radians(point["phi_b_deg"])))
            * (1 + point["x"] + point["y"]), rel=1e-9)
    assert {Path(f).name for f in summary["figures"]} == {
        "loo_loops.png", "loo_scores.png", "activation.png", "shape_space.png"}
    assert (folder / "tables" / "loo_folds.csv").read_text().count("\n") == 14
    # one generated cycle per loop: nothing to resample, so no error bars are claimed
    assert metrics["bootstrap"]["draws"] == 0 and "single cycle" in metrics["bootstrap"]["skipped"]
    assert all(c["pearson_r_sem"] is None for c in summary["comparisons"])


def test_workloopR_duration_trials_end_to_end(tmp_path):
    """The real trials: measured numbers of this implementation (see the README section);
    linear superposition gives activation peaks 0.37/0.71/1.0 for 2/4/6 pulses and the
    6-pulse trial's predicted work has the wrong sign."""
    folder = run_scenario(load_scenario(DURATION), tmp_path / "run")
    summary = json.loads((folder / "summary.json").read_text())
    m = summary["metrics"]
    peaks = m["activation_peak"]
    assert peaks["02_2pulse.ddf"] == pytest.approx(0.37, abs=0.005)
    assert peaks["01_4pulse.ddf"] == pytest.approx(0.71, abs=0.01)
    assert peaks["03_6pulse.ddf"] == pytest.approx(1.0)
    by_name = {c["name"]: c for c in summary["comparisons"]}
    six = by_name["03_6pulse.ddf"]
    assert six["net_work_reference"] < 0 < six["net_work_predicted"]
    assert six["pearson_r"] < 0.7 < min(c["pearson_r"] for n, c in by_name.items()
                                        if n != "03_6pulse.ddf")
    # the cycles table of the files reproduces workloopR's mean work (p2p, cycles 2-4)
    works = [c["work"] for c in m["cycles"]["01_4pulse.ddf"]]
    assert np.mean(works) == pytest.approx(0.0028362363, abs=5e-11)
    # the twitch is fitted to the force scaled by its measured peak
    tw = Twitch(m["twitch"]["c_per_s^k"], m["twitch"]["k"], m["twitch"]["tau_s"])
    assert tw.peak == pytest.approx(1.0, abs=0.05)
    # error bars from 200 draws of the 3 kept cycles: the 6-pulse trial's wrong sign lies
    # far outside them (its predicted work over 10 SE above zero), and the table says the same
    assert m["bootstrap"]["cycles"]["03_6pulse.ddf"] == 3
    assert six["net_work_predicted_interval"][0] > 0
    assert six["net_work_predicted"] > 10 * six["net_work_predicted_sem"]
    rows = (folder / "tables" / "loo_folds.csv").read_text().splitlines()
    header, six_row = rows[0].split(","), next(r for r in rows if r.startswith("03_6pulse"))
    value = dict(zip(header, six_row.split(","), strict=False))
    assert float(value["work_predicted_J_sem"]) == pytest.approx(
        six["net_work_predicted_sem"], rel=1e-6)


# -- the bootstrap of the folds ---------------------------------------------------------------
def _cycled_set(k: int, noise: float, seed: int = 0) -> loo.LoopSet:
    """Three noiseless sculpin loops (48 phases), each given ``k`` cycles: the loop plus
    Gaussian noise (``noise`` per sample, its own stream per loop), the loop their mean."""
    scenario, data, _ = _set("data.noise=0.0", "data.phases=3", "run.samples_per_cycle=48")
    loops = []
    for i, lp in enumerate(data.loops):
        rows = lp.force + noise * np.random.default_rng([seed, i]).standard_normal(
            (k, lp.force.size))
        loops.append(dataclasses.replace(lp, force=rows.mean(axis=0), cycles=rows))
    return dataclasses.replace(data, loops=tuple(loops)), options_from(scenario["analysis"])


def test_bootstrap_of_identical_cycles_has_no_spread():
    """Every cycle equal to the loop: every draw is the loop itself, so each fold's draws
    repeat its scores (to rounding) and the band collapses onto the prediction."""
    data, options = _cycled_set(4, 0.0)
    folds = loo.leave_one_out(data, options)
    for fold, sp in zip(folds, loo.bootstrap(data, folds, options, 5, seed=1), strict=True):
        assert sp.r.sem < 1e-12  # rounding of a mean of equal rows, nothing more
        assert sp.work_predicted.sem < 1e-12 * abs(fold.work_predicted)
        assert sp.work_predicted.low == pytest.approx(fold.work_predicted, rel=1e-12)
        assert np.allclose(sp.band, fold.predicted, rtol=0, atol=1e-9)


def test_bootstrap_standard_error_of_predicted_work_is_the_linear_propagation():
    """With the activations fixed the fit is linear, so a fold's predicted work is a linear
    function g·F̄ of the other loops' mean forces: the bootstrap's variance of it tends to
    Σ_j g_jᵀ S_j g_j (k − 1)/k² (S_j: the sample covariance of loop j's k cycles). g is
    found exactly by unit perturbations; 400 draws give the SD to ~3.5 % (bound 12 %)."""
    k = 6
    data, options = _cycled_set(k, 5.0, seed=3)
    folds = loo.leave_one_out(data, options)
    spreads = loo.bootstrap(data, folds, options, 400, seed=2)

    def work(sample: loo.LoopSet, held: int) -> float:
        others = [j for j in range(len(sample.loops)) if j != held]
        pred = loo.predict(sample, held, loo.fit(sample, others, options), options)
        return net_work(sample.loops[held].length, pred)

    for fold, sp in zip(folds, spreads, strict=True):
        i, var = fold.held_out, 0.0
        for j, lp in enumerate(data.loops):
            if j == i:
                continue
            g = []
            for p in range(lp.force.size):  # the exact gradient of a linear function
                bumped = lp.force.copy()
                bumped[p] += 1.0
                loops = list(data.loops)
                loops[j] = dataclasses.replace(lp, force=bumped)
                g.append(work(dataclasses.replace(data, loops=tuple(loops)), i)
                         - fold.work_predicted / data.work_factor)
            cov = np.cov(lp.cycles, rowvar=False, ddof=1)
            var += float(np.array(g) @ cov @ np.array(g)) * (k - 1) / k**2
        expected = data.work_factor * np.sqrt(var)
        assert sp.work_predicted.sem == pytest.approx(expected, rel=0.12)


@pytest.mark.parametrize("scenario", [SYNTHETIC, ROOT / "scenarios" / "examples" /
                                      "recorded_flowchart.toml"])
def test_a_bootstrap_of_one_draw_is_refused_naming_the_key(scenario):
    from hybridloop.core.errors import ScenarioError

    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario, ["analysis.bootstrap=1"])
    assert err.value.key == "analysis.bootstrap" and "at least 2 draws" in str(err.value)
    assert load_scenario(scenario, ["analysis.bootstrap=0"])["analysis"]["bootstrap"] == 0
