"""workloopR's definitions against the numbers workloopR printed (tests/data/
workloopR_reference.json names where and how each was printed), each compared at its
printed precision (half a unit of the last printed digit)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from hybridloop.data.cycles import SAMPLE_COLUMNS, analyze_cycles, cycle_sample_table
from hybridloop.data.ddf import read_ddf
from hybridloop.data.isometric import isometric_timing
from hybridloop.data.read import read_recording
from hybridloop.data.trials import summary_row, time_correct
from hybridloop.data.workloopr import (
    cycle_samples,
    filtfilt_zero_padded,
    invert_position,
    net_power_workloopr,
    phase_percent,
    trapezoidal_integration,
)

DATA = Path(__file__).resolve().parent / "data"
TRIALS = DATA / "wl_duration_trials"
REF = json.loads((DATA / "workloopR_reference.json").read_text())


def _printed(value: float, printed: str) -> None:
    """|value − printed| ≤ half a unit of the printed last digit (a tie rounded either way
    passes: R prints 2383.3865 as 2383.387)."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    half = 0.5 * 10.0**-decimals
    assert abs(value - float(printed)) <= half * (1 + 1e-9), (value, printed)


@pytest.fixture(scope="module")
def workloop():
    return read_ddf(DATA / "workloop.ddf")


def _trials(definition: str, keep) -> list[dict]:
    with open(TRIALS / "ddfmtimes.csv", newline="") as fh:
        times = {row["File_ID"]: float(row["mtime"]) for row in csv.DictReader(fh)}
    rows = []
    for name in REF["duration_trials_p2p_2_4"]["files"]:
        rec = read_ddf(TRIALS / name)
        a = analyze_cycles(rec, definition, keep, power="workloopR")
        rows.append(summary_row(rec, a.mean_work, a.mean_net_power,
                                phase_percent(rec, from_peak=True), times[name]))
    return rows


def test_net_power_workloopr_lo_2_to_4(workloop):
    ref = REF["net_power_lo_2_4"]
    a = analyze_cycles(workloop, "lo", (2, 3, 4), power="workloopR")
    for c, w, p in zip(a.cycles, ref["work"], ref["net_power"], strict=True):
        _printed(c.work, w)
        _printed(c.net_power("workloopR"), p)
        _printed(net_power_workloopr(workloop, c.start, c.stop), p)
    # hybridloop's default: work ÷ duration (issue 15: 0.0634, 0.0759, 0.0842 W)
    for c, p in zip(a.cycles, ("0.0634", "0.0759", "0.0842"), strict=True):
        _printed(c.net_power("work"), p)
        assert c.net_power_work == pytest.approx(c.work * 1e4 / (c.stop - c.start))


def test_per_sample_outputs_match_workloopr_column_means(workloop):
    ref = REF["cycle_a_column_means"]
    a = analyze_cycles(workloop, "lo", (ref["cycle"],))
    table = cycle_sample_table(workloop, a)
    for name, value in ref["means"].items():
        column = table[:, SAMPLE_COLUMNS.index(name)]
        assert np.nanmean(column) == pytest.approx(value, rel=ref["relative_tolerance"]), name
    c = a.cycles[0]
    samples = cycle_samples(workloop, c.start, c.stop)
    assert np.isnan(samples["inst_velocity"][0]) and samples["percent_of_cycle"][-1] == 100.0
    # the filtered velocity is pulled toward zero at the cycle's edges (R's zero padding)
    v, fv = samples["inst_velocity"], samples["filt_velocity"]
    assert abs(fv[-1]) < 0.5 * abs(np.mean(v[-20:]))


def test_duration_trials_summary_phase_and_time_correction():
    ref = REF["duration_trials_p2p_2_4"]
    rows = _trials("p2p", (2, 3, 4))
    drift = time_correct(rows)
    assert drift["order"] == ref["files"]
    for k, r in enumerate(rows):
        assert r["cycle_frequency"] == 28 and r["amplitude"] == 3.15
        assert r["stimulus_pulses"] == ref["stimulus_pulses"][k]
        assert r["stimulus_frequency"] == ref["stimulus_frequency"][k]
        _printed(r["phase_percent"], ref["phase_from_peak"][k])
        _printed(r["mean_work"], ref["mean_work"][k])
        _printed(r["mean_net_power"], ref["mean_power"][k])
        _printed(r["time_corrected_mean_work"], ref["time_corrected_work"][k])
        _printed(r["time_corrected_mean_net_power"], ref["time_corrected_power"][k])
    one_to_four = REF["duration_trials_time_correct_mtime_1_to_4"]
    for k, r in enumerate(rows):
        r["time"] = k + 1.0
    time_correct(rows)
    for k, r in enumerate(rows):
        _printed(r["time_corrected_mean_work"], one_to_four["time_corrected_work"][k])
        _printed(r["time_corrected_mean_net_power"], one_to_four["time_corrected_power"][k])


def test_lo_cycle_3_and_the_sign_disagreement_of_workloopr_power():
    ref = REF["duration_trials_lo_3"]
    rows = _trials("lo", (3,))
    for k, r in enumerate(rows):
        _printed(r["mean_work"], ref["mean_work"][k])
        _printed(r["mean_net_power"], ref["mean_power"][k])
    six = rows[2]  # 03_6pulse.ddf: negative work, positive workloopR power
    assert six["mean_work"] < 0 < six["mean_net_power"]
    c = analyze_cycles(read_ddf(TRIALS / "03_6pulse.ddf"), "lo", (3,)).cycles[0]
    assert c.net_power("work") < 0  # hybridloop's default agrees with the work's sign


def test_phase_from_l0_is_a_quarter_cycle_after_the_peak():
    for name, printed in zip(REF["duration_trials_p2p_2_4"]["files"],
                             REF["duration_trials_p2p_2_4"]["phase_from_peak"], strict=True):
        rec = read_ddf(TRIALS / name)
        expected = (float(printed) + 25 + 50) % 100 - 50
        assert phase_percent(rec) == pytest.approx(expected, abs=0.005)


@pytest.mark.parametrize("ref", REF["isometric"], ids=lambda r: r["call"][:40])
def test_isometric_timing(ref):
    rec = read_recording(DATA / ref["file"]).with_gear_ratio(ref["gear_ratio"])
    if rec.kind == "unknown":
        from dataclasses import replace

        rec = replace(rec, kind="twitch")
    rise = [p for p, _, _ in ref["rise"]]
    relax = [p for p, _, _ in ref["relaxation"]] if rec.kind == "twitch" else None
    got = isometric_timing(rec, rise, relax)
    _printed(got["stimulus_time"], ref["stimulus"][0])
    _printed(got["stimulus_force"], ref["stimulus"][1])
    _printed(got["peak_time"], ref["peak"][0])
    _printed(got["peak_force"], ref["peak"][1])
    for key in ("rise", "relaxation"):
        assert [p["percent"] for p in got[key]] == [p for p, _, _ in ref[key]]
        for point, (_, t, f) in zip(got[key], ref[key], strict=True):
            _printed(point["time"], t)
            _printed(point["force"], f)


def test_isometric_cli_json_and_bad_percentages(capsys):
    from hybridloop.cli.main import cli

    assert cli(["isometric", str(DATA / "twitch.ddf"), "--rise", "25,50", "--relax", "75",
                "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"stimulus_time", "stimulus_force", "peak_time", "peak_force",
                        "rise", "relaxation"}
    assert [p["percent"] for p in out["rise"]] == [25, 50]
    _printed(out["rise"][0]["time"], "0.1057")
    _printed(out["relaxation"][0]["force"], "365.5155")
    assert cli(["isometric", str(DATA / "twitch.ddf"), "--rise", "0,90"]) == 2
    assert "--rise: percentages must lie strictly between 0 and 100, got 0" in (
        capsys.readouterr().err)


def test_trapezoidal_integration_of_a_circle_and_inverted_position(workloop):
    t = np.linspace(0, 2 * np.pi, 1000)
    area = trapezoidal_integration(10 + 2 * np.sin(t), 20 + 2 * np.cos(t))
    assert area == pytest.approx(4 * np.pi, abs=1e-4)  # workloopR's example: π r², r = 2
    flipped = invert_position(workloop)
    assert np.array_equal(flipped.length, -workloop.length)
    w = analyze_cycles(workloop, "lo", (3,)).cycles[0].work
    start, stop = workloop.cycle_bounds("lo")[2]
    assert -trapezoidal_integration(flipped.length[start:stop] * 1e-3,
                                    flipped.force[start:stop] * 1e-3) == pytest.approx(-w)


def test_zero_padded_filtfilt_is_r_signals():
    """R signal's filtfilt on workloop.ddf as workloopR reads it (the file's all-zero last
    row included) gives 0.163 at the last sample row, whose raw value is 0.506 (issue 15);
    in the interior it agrees with SciPy's filtfilt."""
    from scipy import signal

    rec = read_ddf(DATA / "workloop.ddf", drop_artefact=False)
    b, a = signal.butter(2, 0.05)
    smooth = filtfilt_zero_padded(b, a, rec.length)
    _printed(rec.length[-2], "0.506")
    _printed(smooth[-2], "0.163")
    interior = slice(500, -500)
    assert np.allclose(smooth[interior], signal.filtfilt(b, a, rec.length)[interior],
                       atol=1e-9)
