"""Recorded data from any lab or model: units, sine cycles, stimulus assignment, pulse
trains, measured activations with a lag, bounds reported, options refused only when set."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from hybridloop import load_scenario
from hybridloop.core.errors import ScenarioError
from hybridloop.data.recording import Recording, read_csv
from hybridloop.data.stimulus import train_spikes
from hybridloop.data.units import choices, energy_unit, si_factor
from hybridloop.fitting import loo as loo
from hybridloop.fitting.activation_sources import fit_report, spectral
from hybridloop.fitting.loopsets import twitch_from_config
from hybridloop.scenario.load import validate
from hybridloop.workflows.leave_one_out import build_loopset, options_from
from hybridloop.workflows.runner import run_scenario

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
SI = {"time": {"s": 1, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "ns": 1e-9},
      "length": {"m": 1, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "nm": 1e-9},
      "force": {"N": 1, "mN": 1e-3, "uN": 1e-6, "µN": 1e-6, "nN": 1e-9, "pN": 1e-12}}


def _csv(path: Path, columns: dict[str, np.ndarray]) -> Path:
    rows = zip(*columns.values(), strict=True)
    path.write_text(",".join(columns) + "\n" + "\n".join(
        ",".join(f"{v:.15g}" for v in row) for row in rows) + "\n")
    return path


@pytest.mark.parametrize("kind", ["time", "length", "force"])
def test_every_unit_round_trips_against_si(kind, tmp_path):
    """One physical loop written in each unit reads back to the same SI values and work."""
    t = np.arange(801) / 4000.0  # s: 4 periods of 20 Hz, 200 samples each
    L, F = 2e-4 * np.sin(2 * np.pi * 20 * t), 5e-3 * (1 + np.cos(2 * np.pi * 20 * t))
    works = []
    for unit, factor in SI[kind].items():
        assert unit in choices(kind) and si_factor(kind, unit) == factor
        scale = {"time": 1.0, "length": 1.0, "force": 1.0, kind: 1.0 / factor}
        units = {"time_unit": "s", "length_unit": "m", "force_unit": "N", f"{kind}_unit": unit}
        path = _csv(tmp_path / f"{kind}_{unit}.csv", {"time": t * scale["time"],
                    "length": L * scale["length"], "force": F * scale["force"]})
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a unit of the table is never "non-standard"
            rec = read_csv(path, cycle_frequency=20.0, **units)
        np.testing.assert_allclose(rec.time, t, rtol=1e-13)
        mx, nf = rec.si_factors()
        np.testing.assert_allclose(rec.length * mx, L, rtol=1e-13)
        np.testing.assert_allclose(rec.force * nf, F, rtol=1e-13)
        works.append([c.work for c in rec.analyze("sine", contiguous=True)])
    np.testing.assert_allclose(works, [works[0]] * len(works), rtol=1e-12)
    # W = −∮F dL = −π·5e-3·2e-4 J; the trapezoid path gives −(N/2)·sin(2π/N) of that / π
    exact = -5e-3 * 2e-4 * 100 * np.sin(2 * np.pi / 200)
    np.testing.assert_allclose(works[0], exact, rtol=1e-9)


def test_energy_units_are_named():
    assert energy_unit("nm", "pN") == ("pN·nm (zJ)", pytest.approx(1e-21))
    assert energy_unit("mm", "mN")[0] == "mN·mm (µJ)"
    assert energy_unit("nm", "nN")[0] == "nN·nm (aJ)"
    with pytest.raises(ValueError, match="length unit must be one of"):
        si_factor("length", "furlong")


def _sine(n_samples: int, start_phase: float, fs: float = 1000.0, f: float = 10.0
          ) -> Recording:
    t = np.arange(n_samples) / fs
    phi = 2 * np.pi * f * t + start_phase
    return Recording(t, 0.5 * np.sin(phi), 100 + 20 * np.cos(phi), np.zeros_like(t), fs,
                     cycle_frequency=f)


@pytest.mark.parametrize(("samples", "phase", "cycles"), [
    (301, 0.0, 3),      # three periods from phase 0 with the closing sample: 3 whole cycles
    (300, 0.0, 2),      # the closing sample missing: the third cycle is not whole
    (300, 1.0, 2),      # starting mid-cycle: k − 1 = 2
    (310, 4.0, 2)])
def test_sine_cycles_on_three_period_records(samples, phase, cycles):
    rec = _sine(samples, phase)
    bounds = rec.cycle_bounds("sine")
    assert len(bounds) == cycles
    assert all(stop - start == 100 for start, stop in bounds)  # one period each
    # F = F0 + ΔL·E″ cos φ, L = ΔL sin φ: the trapezoid path of N samples gives
    # W = −E″ΔL²·(N/2)·sin(2π/N) (→ −π E″ ΔL² as N → ∞); mm·mN = µJ
    exact = -20 * 0.5 * 50 * np.sin(2 * np.pi / 100) * 1e-6
    for c in rec.analyze("sine", contiguous=True):
        assert c.work == pytest.approx(exact, rel=1e-6)
        assert c.work == pytest.approx(-np.pi * 20 * 0.5 * 1e-6, rel=1e-3)


def test_a_train_one_sample_before_the_boundary_drives_the_next_cycle():
    from hybridloop.fitting.loopsets import loop_from_recording

    rec = _sine(301, 0.0)
    rec.stimulus[99:105] = 1.0  # starts one sample before phase 0 of cycle 2
    cycles = rec.analyze("sine")
    assert cycles[0].stimulus_phase_deg is None
    assert cycles[1].stimulus_phase_deg == pytest.approx(356.4, abs=1e-6)  # wraps: −3.6°
    loop = loop_from_recording(rec, "sine", (2, 2), 64)  # was "no stimulus in cycles"
    assert np.degrees(loop.stimulus_phase) == pytest.approx(356.4, abs=1e-6)


def test_a_long_pulse_is_a_train_every_spike_interval():
    rec = _sine(1001, 0.0, fs=10_000.0)
    rec.stimulus[100:280] = 1.0  # an 18 ms drive
    assert np.allclose(train_spikes(rec, 0.0, 1.0, 5e-3) - rec.time[100],
                       [0.0, 5e-3, 10e-3, 15e-3])
    assert train_spikes(rec, 0.0, 1.0, 0.0).size == 1
    from hybridloop.fitting.activation_sources import warn_long_pulses
    with pytest.warns(UserWarning, match="lasts 18 ms and counts as one spike"):
        warn_long_pulses([rec], {"spike_interval": 0.0})


def test_twitch_file_in_ms_obeys_the_time_unit(tmp_path):
    src = read_csv(DATA / "twitch_csv" / "twitch004.ddf.csv")
    _csv(tmp_path / "twitch_ms.csv", {"time": 1e3 * src.time, "length": src.length,
                                      "force": src.force, "stimulus": src.stimulus})
    act = {"source": "twitch-file", "twitch": "twitch_ms.csv"}
    in_s, _ = twitch_from_config({**act, "twitch": str(DATA / "twitch_csv" /
                                                       "twitch004.ddf.csv")}, tmp_path)
    in_ms, _ = twitch_from_config(act, tmp_path, {"time_unit": "ms", "length_unit": "mm",
                                                  "force_unit": "mN"})
    assert in_ms.tau == pytest.approx(in_s.tau, rel=1e-6) and in_s.tau < 0.05  # s, not 2 s
    assert in_ms.k == pytest.approx(in_s.k, rel=1e-6)


def test_spectral_lag_is_the_periodic_steady_first_order_lag():
    from scipy.integrate import solve_ivp

    f, tau = 5.0, 8e-3
    def s(t):
        return np.exp(3 * (np.cos(2 * np.pi * f * t - 1.0) - 1))
    sol = solve_ivp(lambda t, a: (s(t) - a) / tau, (0, 10 / f), [0.0], rtol=1e-11,
                    atol=1e-13, dense_output=True)
    t = 9 / f + np.arange(256) / 256 / f
    np.testing.assert_allclose(spectral(s(t), 2 * np.pi * f, tau), sol.sol(t)[0], atol=1e-8)


def _column_set(tmp_path: Path, tau: float) -> list[str]:
    """Six loops (5 Hz, ±0.5 µm, time in ms, force in µN): a drive column s_i, the force
    a_i·F_A with a_i the lagged drive, integrated independently of the fit's method."""
    from scipy.integrate import solve_ivp

    f, names = 5.0, []
    t = np.arange(3 * 400 + 1) / 2000.0
    for i, theta in enumerate(np.linspace(0, 2 * np.pi, 6, endpoint=False)):
        def s(x, th=theta):
            return 0.8 * np.exp(2 * (np.cos(2 * np.pi * f * x - th) - 1))
        sol = solve_ivp(lambda x, a, s=s: (s(x) - a) / tau, (0, 8 / f), [0.0],
                        rtol=1e-11, atol=1e-13, dense_output=True)
        a = sol.sol(5 / f + t)[0]
        phi = 2 * np.pi * f * t
        force = a * (100 + 0.5 * (60 * np.sin(phi) + 40 * np.cos(phi)))
        stim = (np.abs(np.angle(np.exp(1j * (phi - theta)))) < 0.05).astype(float)
        path = _csv(tmp_path / f"loop{i}.csv", {"time": 1e3 * t, "length": 0.5 * np.sin(phi),
                    "force": force, "stimulus": stim, "drive": s(t)})
        names.append(path.name)
    return names


def test_column_activation_with_a_fitted_lag_recovers_the_lag(tmp_path):
    tau = 8e-3
    files = _column_set(tmp_path, tau)
    scenario = tmp_path / "column.toml"
    scenario.write_text(f'name = "column"\ndescription = "x"\n[data]\ntype = "files"\n'
                        f'files = {json.dumps(files)}\ncycles = "sine"\ntime_unit = "ms"\n'
                        'length_unit = "um"\nforce_unit = "uN"\n[data.activation]\n'
                        'source = "column"\ncolumn = "drive"\nfit_lag = true\nlag = 2.0\n'
                        '[analysis]\ntype = "leave-one-out"\nshape_space = false\n'
                        '[run]\nsamples_per_cycle = 200\n')
    sc = load_scenario(scenario)
    data, _ = build_loopset(sc)
    opts = options_from(sc["analysis"], sc["data"]["activation"])
    full = loo.fit(data, list(range(6)), opts)
    assert full.params["lag"] == pytest.approx(tau, rel=0.02)
    # the drive peaks at 0.8 and is divided by that common maximum: F_A0 = 0.8·100
    assert full.params["F_A0"] == pytest.approx(80.0, rel=0.02)
    assert not full.at_bound
    summary = json.loads((run_scenario(sc, tmp_path / "run") / "summary.json").read_text())
    m = summary["metrics"]
    assert min(m["pearson_r"].values()) > 0.999
    assert m["work_recording_units"]["unit"] == "uN·um (pJ)"
    for name, w in m["work_recording_units"]["measured"].items():
        assert w * 1e-12 == pytest.approx(next(c["net_work_reference"] for c in
                                               summary["comparisons"] if c["name"] == name))


def test_a_parameter_at_its_bound_is_reported():
    """A set generated with linear summation: the fitted λ goes to its lower bound (linear)
    and the summary says so for the all-loop fit and every fold."""
    scenario = load_scenario(ROOT / "scenarios" / "paper" / "fig5_sculpin_synthetic.toml",
                             ["data.noise=0.0", "analysis.summation=\"saturating\""])
    data, _ = build_loopset(scenario)
    opts = options_from(scenario["analysis"])
    full = loo.fit(data, list(range(len(data.loops))), opts)
    assert full.at_bound == {"saturation": "lower"}
    assert full.params["saturation"] == pytest.approx(loo.SATURATION_BOUNDS[0], rel=1e-3)
    report = fit_report(data, [], full)["parameters_at_bound"]
    assert report == [{"fit": "all loops", "parameter": "saturation", "bound": "lower",
                       "value": full.params["saturation"]}]


def test_only_explicit_options_that_do_not_apply_are_refused():
    duration = ROOT / "scenarios" / "examples" / "workloopR_duration.toml"
    with pytest.raises(ScenarioError, match=r"drop data\.activation\.twitch"):
        load_scenario(duration, ['data.activation.source="parameters"'])
    ok = load_scenario(duration, ['data.activation.source="parameters"',
                                  'data.activation.twitch=""'])
    assert ok["data"]["activation"]["twitch"] == ""  # "" clears the file name
    raw = {"name": "x", "data": {"type": "files", "files": ["a.csv", "b.csv", "c.csv"],
                                 "activation": {"source": "column", "column": "ca",
                                                "fit_lag": True}},
           "analysis": {"type": "leave-one-out"}}
    assert validate(raw)["data"]["activation"]["fit_latency"] is None  # unset: no conflict
    raw["data"]["activation"]["fit_latency"] = False
    with pytest.raises(ScenarioError, match=r"applies to source = \"twitch-file\" only.*"
                                            r"drop data\.activation\.fit_latency"):
        validate(raw)


def test_a_loop_from_a_recording_uses_whole_cycles_only():
    """Without data.keep the last lo cycle of a clean 5 Hz sine at 1 kHz (250 samples, not
    200: it runs to the record's end) enters no loop (issue 13: whole cycles only)."""
    from hybridloop.data.cycles import select_cycles
    from hybridloop.data.recording import Recording

    fs, f = 1000.0, 5.0
    t = np.arange(int(3.6 * fs / f)) / fs
    rec = Recording(t, 0.5 * np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t),
                    np.zeros_like(t), fs, {"time": "s", "length": "mm", "force": "mN"},
                    cycle_frequency=f)
    bounds = rec.cycle_bounds("lo")
    assert [e - s for s, e in bounds] == [200, 200, 250]
    assert select_cycles(rec, "lo").kept == (1, 2)


def _duration_trials() -> dict:
    return load_scenario(ROOT / "scenarios" / "examples" / "workloopR_duration.toml")


def test_cycle_bounds_are_computed_once_per_recording_of_a_loop_set(monkeypatch):
    """A loop set cuts each recording once (the loop, its activation, its cycle table)."""
    import hybridloop.data.cycles as cycles

    calls = []
    real = cycles.cycle_bounds

    def counted(rec, definition="lo"):
        calls.append((rec.name, definition))
        return real(rec, definition)

    monkeypatch.setattr(cycles, "cycle_bounds", counted)
    data, meta = build_loopset(_duration_trials())
    names = [lp.name for lp in data.loops]
    assert sorted(calls) == sorted((n, "p2p") for n in names) and len(names) == 4
    assert list(meta["cycles"]) == names
    assert [c["index"] for c in meta["cycles"][names[0]]] == [2, 3, 4]


def test_data_keep_lists_and_ranges_are_one_grammar():
    """data.keep = "2,3,4" is "2:4"; "2,4" keeps two cycles, as analyze --keep does."""
    scenario = _duration_trials()
    ranged, _ = build_loopset(scenario)
    listed, _ = build_loopset(load_scenario(scenario.source, ["data.keep='2,3,4'"]))
    for a, b in zip(ranged.loops, listed.loops, strict=True):
        assert np.array_equal(a.force, b.force) and np.array_equal(a.spikes, b.spikes)
    two, meta = build_loopset(load_scenario(scenario.source, ["data.keep='2,4'"]))
    assert [c["index"] for c in meta["cycles"]["01_4pulse.ddf"]] == [2, 4]
    assert not np.array_equal(two.loops[0].force, ranged.loops[0].force)
    with pytest.raises(ScenarioError, match=r"key 'data.keep': expected 1 <= first <= last, "
                       r"got '4:2'"):
        load_scenario(scenario.source, ["data.keep='4:2'"])


def test_a_recording_keeps_what_it_derived_on_itself_only():
    """Frequency, bounds, pulses and trains are kept in the recording's own memo."""
    rec = read_csv(DATA / "twitch_csv" / "twitch004.ddf.csv")
    rec.frequency()
    from hybridloop.data.stimulus import trains

    trains(rec)
    fields = {"time", "length", "force", "stimulus", "sample_rate", "units", "kind",
              "cycle_frequency", "amplitude", "protocol", "stimulus_train", "file", "mtime",
              "gear_ratio", "extra"}
    assert set(vars(rec)) == fields | {"_memo"}
    assert {key[0] for key in rec._memo} == {"frequency", "pulses", "trains"}
