"""Cycles, work, power and stimulus phase of recordings against workloopR's published numbers.

References (workloopR's tests and docs, README of the data): work per cycle of workloop.ddf
for L0-to-L0 cycles 2-4 (gear ratio 1) and peak-to-peak cycles 3-5 (gear ratio 2), the mean
work of the duration trials (p2p, cycles 2-4), and twitch and tetanus timings; each is
compared at its printed precision (half a unit of the last printed digit).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from hybridloop import DataFileError
from hybridloop.data.ddf import read_ddf
from hybridloop.data.read import read_recording
from hybridloop.data.recording import (
    Recording,
    fatigue_drift,
    find_peaks_runs,
    run_order,
)

DATA = Path(__file__).resolve().parent / "data"
TRIALS = DATA / "wl_duration_trials"


def _printed(value: float, printed: str) -> None:
    """|value − printed| ≤ half a unit of the printed last digit."""
    decimals = len(printed.split(".")[1])
    assert abs(value - float(printed)) <= 0.5 * 10.0**-decimals, (value, printed)


@pytest.fixture(scope="module")
def workloop() -> Recording:
    return read_ddf(DATA / "workloop.ddf")


def test_work_lo_cycles_2_to_4(workloop):
    cycles = workloop.analyze("lo", "2:4")
    assert [c.index for c in cycles] == [2, 3, 4]
    for c, ref in zip(cycles, ("0.002263076", "0.002708145", "0.003007098"), strict=True):
        _printed(c.work, ref)


def test_work_p2p_cycles_3_to_5_gear_ratio_2(workloop):
    geared = workloop.with_gear_ratio(2.0)
    cycles = geared.analyze("p2p", "3:5")
    for c, ref in zip(cycles, ("0.002785397", "0.003147250", "0.003305744"), strict=True):
        _printed(c.work, ref)
    # the lever divides length and multiplies force: work is unchanged, the loop is not
    assert np.allclose(geared.length, workloop.length / 2)
    assert np.allclose(geared.force, workloop.force * 2)
    assert geared.amplitude == pytest.approx(3.15 / 2) and geared.gear_ratio == 2.0


@pytest.mark.parametrize(("name", "ref"), [
    ("01_4pulse.ddf", "0.0028362363"), ("02_2pulse.ddf", "0.0009686570"),
    ("03_6pulse.ddf", "-0.0001310863"), ("04_4pulse.ddf", "0.0024082708")])
def test_duration_trials_mean_work_p2p_2_to_4(name, ref):
    cycles = read_ddf(TRIALS / name).analyze("p2p", "2:4")
    _printed(float(np.mean([c.work for c in cycles])), ref)


def test_twitch_and_tetanus_timing():
    twitch = read_ddf(DATA / "twitch.ddf").isometric_timing()
    _printed(twitch["time_stim"], "0.1002")
    _printed(twitch["force_stim"], "224.067")
    _printed(twitch["force_peak"], "412.4495")
    _printed(twitch["time_peak"], "0.1141")
    tetanus = read_ddf(DATA / "tetanus.ddf")
    assert tetanus.kind == "tetanus"
    timing = tetanus.isometric_timing()
    _printed(timing["time_stim"], "0.1002")
    _printed(timing["force_stim"], "141.0045")
    _printed(timing["force_peak"], "2626.289")
    _printed(timing["time_peak"], "0.1364")


def test_net_power_is_work_over_cycle_duration(workloop):
    for c in workloop.analyze("p2p", "2:5"):  # the last "cycle" stops where the sine stops
        assert c.net_power() == pytest.approx(c.work * 1e4 / (c.stop - c.start))
        assert (c.stop - c.start) / 1e4 == pytest.approx(1 / 28, abs=2e-4)  # one period


def test_cycle_definitions_are_offset_by_a_quarter_cycle(workloop):
    lo, p2p = workloop.cycle_bounds("lo"), workloop.cycle_bounds("p2p")
    assert len(lo) == len(p2p) == 6
    quarter = 1e4 / 28 / 4
    for (a, _), (b, _) in zip(lo[1:-1], p2p[1:-1], strict=True):
        assert abs((b - a) - quarter) < 5  # samples


def test_stimulus_phase_is_that_of_the_train_whatever_the_cycle_definition(workloop):
    phases = [c.stimulus_phase_deg for d in ("lo", "p2p") for c in workloop.analyze(d, (2, 5))]
    assert np.ptp(phases) < 2.0  # degrees: one train per cycle at one phase


def _sine_recording(phase_deg: float, pulses: int = 3) -> Recording:
    fs, f = 5000.0, 10.0
    t = np.arange(1, 5001) / fs
    length = 1.0 + 0.5 * np.sin(2 * np.pi * f * t)
    stim = np.zeros_like(t)
    for cycle in range(9):
        for p in range(pulses):
            k = int(round((cycle + phase_deg / 360.0) * fs / f)) + 10 * p
            stim[k] = 1.0
    return Recording(t, length, 100 + 10 * np.cos(2 * np.pi * f * t), stim, fs,
                     cycle_frequency=f)


@pytest.mark.parametrize("phase", [45.0, 200.0, 350.0])
def test_stimulus_phase_of_a_synthetic_sine(phase):
    rec = _sine_recording(phase)
    two_samples = 2 * 360 * 10 / 5000  # the pulse is placed on the nearest sample
    for d in ("lo", "p2p"):
        for c in rec.analyze(d, (2, 8)):
            assert abs((c.stimulus_phase_deg - phase + 180) % 360 - 180) <= two_samples


def test_work_of_a_synthetic_ellipse_closed_form():
    # F = F0 + ΔL E″ cos φ with L = ΔL sin φ: W = −∮F dL = −π E″ ΔL² per cycle (mm·mN = µJ)
    rec = _sine_recording(90.0)
    exact = -np.pi * 20.0 * 0.25 * 1e-6
    for c in rec.analyze("lo", "2:8", contiguous=True):
        assert c.work == pytest.approx(exact, rel=1e-4)
    for c in rec.analyze("p2p", "2:8"):  # the step left out is at a peak: dL ≈ 0
        assert c.work == pytest.approx(exact, rel=5e-4)
    # workloopR's lo cycles leave out the step at L0: F(0)·ΔL·2π/500 = 110·0.5·2π/500 µJ
    for c in rec.analyze("lo", "2:8"):
        assert c.work - exact == pytest.approx(110 * 0.5 * 2 * np.pi / 500 * 1e-6, rel=0.01)


def test_find_peaks_runs_small_example():
    x = np.array([0, 1, 2, 3, 2, 1, 0, 1, 2, 3, 4, 3, 2, 1, 2], dtype=float)
    assert find_peaks_runs(x, 3) == [(3, 0, 6), (10, 6, 13)]
    assert find_peaks_runs(x, 4) == []


def test_too_few_cycles_or_bad_keep_is_a_data_error(workloop):
    with pytest.raises(DataFileError, match=r"cycle\(s\) 7, 8, 9 requested but the "
                       "recording has 6 complete lo cycles"):
        workloop.analyze("lo", "5:9")
    flat = Recording(np.arange(100) / 1e3, np.zeros(100), np.ones(100), np.zeros(100), 1e3)
    with pytest.raises(DataFileError, match="does not oscillate"):
        flat.analyze("lo")


def test_run_order_and_fatigue_drift_of_the_duration_trials():
    with open(TRIALS / "ddfmtimes.csv", newline="") as fh:
        times = {row["File_ID"]: float(row["mtime"]) for row in csv.DictReader(fh)}
    recs = []
    for name in ("04_4pulse.ddf", "02_2pulse.ddf", "01_4pulse.ddf", "03_6pulse.ddf"):
        rec = read_ddf(TRIALS / name)
        rec.mtime = times[name]
        recs.append(rec)
    ordered = run_order(recs)
    assert [r.name for r in ordered] == sorted(times)
    works = [float(np.mean([c.work for c in r.analyze("p2p", "2:4")])) for r in ordered]
    drift = fatigue_drift(works, [r.mtime for r in ordered])
    # trial 4 repeats trial 1: 0.0024082708 / 0.0028362363 - 1 = -15.09 %
    assert drift["relative_change"] == pytest.approx(0.0024082708 / 0.0028362363 - 1, rel=1e-6)
    assert drift["corrected"][-1] == pytest.approx(works[0])
    assert drift["rate_per_s"] == pytest.approx((works[-1] - works[0]) / 639.0)


def test_fatigue_drift_closed_form():
    drift = fatigue_drift([1.0, 0.5, 0.8], [0.0, 1.0, 2.0])
    assert drift["corrected"] == pytest.approx([1.0, 0.6, 1.0])
    with pytest.raises(ValueError):
        fatigue_drift([1.0], [0.0])


def test_cli_analyze_json_and_figures(tmp_path, capsys):
    from hybridloop.cli.main import cli

    out = tmp_path / "figs"
    code = cli(["analyze", str(DATA / "workloop.ddf"), "--cycles", "p2p", "--keep", "3:5",
                "--gear-ratio", "2", "--json", "--out", str(out)])
    assert code == 0
    entries = json.loads(capsys.readouterr().out)
    assert isinstance(entries, list) and len(entries) == 1
    entry = entries[0]
    assert Path(entry["file"]).name == "workloop.ddf"
    assert [c["index"] for c in entry["cycles"]] == [3, 4, 5]
    for c, ref in zip(entry["cycles"], ("0.002785397", "0.003147250", "0.003305744"),
                      strict=True):
        _printed(c["work"], ref)
        assert c["net_power"] == pytest.approx(c["work"] * 28, rel=0.01)
        assert 0.0 <= c["stimulus_phase_deg"] < 10.0
    assert (out / "workloop.png").stat().st_size > 10_000
    assert Path(entry["figure"]) == out / "workloop.png"


def test_cli_analyze_same_file_twice_gives_two_figures_and_no_drift(tmp_path, capsys):
    from hybridloop.cli.main import cli

    path = str(DATA / "workloop.ddf")
    assert cli(["analyze", path, path, "--json", "--out", str(tmp_path)]) == 0
    entries = json.loads(capsys.readouterr().out)
    assert len({e["figure"] for e in entries}) == 2
    assert all("time_corrected_mean_work" not in e for e in entries)


def test_csv_with_a_trailing_blank_line_is_read(tmp_path):
    from hybridloop import read_recording

    t = np.arange(200) / 1000.0
    rows = [f"{a:.4f},{np.sin(2 * np.pi * 10 * a):.6f},{np.cos(2 * np.pi * 10 * a):.6f}"
            for a in t]
    path = tmp_path / "loop.csv"
    path.write_text("time,length,force\n" + "\n".join(rows) + "\n\n")
    assert read_recording(path).time.size == 200


def test_cli_analyze_table_run_order_and_errors(tmp_path, capsys):
    from hybridloop.cli.main import cli

    files = [str(TRIALS / n) for n in ("04_4pulse.ddf", "01_4pulse.ddf", "02_2pulse.ddf")]
    code = cli(["analyze", *files, "--cycles", "p2p", "--keep", "2:4", "--no-figures",
                "--run-times", str(TRIALS / "ddfmtimes.csv")])
    text = capsys.readouterr().out
    assert code == 0
    assert "run order: 01_4pulse.ddf, 02_2pulse.ddf, 04_4pulse.ddf" in text
    assert "0.002836236" in text and "(-15.1 %)" in text
    assert cli(["analyze", str(DATA / "bad" / "invalid_exp.ddf"), "--no-figures"]) == 2
    err = capsys.readouterr().err
    assert "invalid_exp.ddf:17: unknown stimulus action" in err and "Traceback" not in err
    assert cli(["analyze", str(DATA / "workloop.ddf"), "--keep", "4-6"]) == 2
    assert ("--keep: expected cycle numbers and ranges such as 2:4, 2,4 or 1,3:5 (1-based, "
            "inclusive), got '4-6'") in capsys.readouterr().err


def test_csv_recording_without_protocol_finds_its_frequency(tmp_path):
    rec = _sine_recording(120.0)
    path = tmp_path / "loop.csv"
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["Time", "Position", "Force", "Stim"])
        writer.writerows(zip(rec.time, rec.length, rec.force, rec.stimulus, strict=True))
    table = read_recording(path)
    assert table.cycle_frequency is None
    assert table.frequency() == pytest.approx(10.0, rel=1e-6)
    for c in table.analyze("p2p", "2:8"):
        assert c.stimulus_phase_deg == pytest.approx(120.0, abs=1.5)
    bad = tmp_path / "bad.csv"
    bad.write_text("time,length,force\n0,1,2\n1,1,3\n1,1,3\n")
    with pytest.raises(DataFileError, match=r"bad\.csv:4: time must increase"):
        read_recording(bad)


def test_cli_analyze_prints_every_file_it_writes(tmp_path, capsys):
    from hybridloop.cli.main import cli

    out = tmp_path / "figs"
    assert cli(["analyze", str(DATA / "workloop.ddf"), "--tables", "--out", str(out)]) == 0
    wrote = [line.removeprefix("wrote ") for line in capsys.readouterr().out.splitlines()
             if line.startswith("wrote ")]
    assert wrote == [str(out / "workloop.png"), str(out / "workloop.cycles.csv")]
    assert sorted(p.name for p in out.iterdir()) == ["workloop.cycles.csv", "workloop.png"]
