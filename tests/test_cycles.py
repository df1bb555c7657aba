"""Whole cycles, t2t cycles, kept-cycle selections, folders and long recordings.

References: closed forms on synthetic sines (the loop integral of one period, the cycle
count of a recording), workloopR's cycle sample counts on workloop.ddf (issue 15: 357 per
cycle, 281 for the last p2p piece) and pracma's findpeaks indices (checked with pracma
2.4.2: (peak, start, end) + 1 on workloop.ddf's smoothed length)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hybridloop import DataFileError
from hybridloop.core.errors import HybridloopError, ScenarioError
from hybridloop.core.work import net_work
from hybridloop.data.cycles import analyze_cycles, parse_keep
from hybridloop.data.ddf import read_ddf
from hybridloop.data.recording import Recording, find_peaks_runs, read_csv
from hybridloop.data.workloopr import workloopr_peaks

DATA = Path(__file__).resolve().parent / "data"
TRIALS = DATA / "wl_duration_trials"


def _sine(fs=1000.0, f=5.0, n=2000, offset=0.0, phase0=0.0) -> Recording:
    t = np.arange(1, n + 1) / fs
    w = 2 * np.pi * f * t
    return Recording(t, offset + np.sin(w + phase0), 1 + 0.5 * np.sin(w + 1),
                     np.zeros_like(t), fs, cycle_frequency=f)


@pytest.fixture(scope="module")
def workloop():
    return read_ddf(DATA / "workloop.ddf")


def test_the_last_lo_cycle_of_a_clean_sine_is_not_whole():
    rec = _sine()  # 5 Hz at 1 kHz: 200 samples per cycle (issue 10)
    assert [b - a for a, b in rec.cycle_bounds("lo")][-1] == 250
    a = analyze_cycles(rec, "lo")
    assert [c.index for c in a.excluded] == [9]
    assert all(abs(c.stop - c.start - 200) <= 1 for c in a.cycles)
    named = analyze_cycles(rec, "lo", (8, 9))  # --keep names it: kept, as workloopR would
    assert [c.index for c in named.cycles] == [8, 9] and not named.excluded
    assert named.cycles[1].work / named.cycles[0].work > 2  # "about doubled"


@pytest.mark.parametrize("definition", ["lo", "p2p", "t2t"])
def test_every_whole_cycle_is_the_loop_integral_of_one_period(definition):
    rec = _sine()
    period = net_work(rec.length[:200] * 1e-3, rec.force[:200] * 1e-3)
    assert period == pytest.approx(-np.pi * 0.5 * np.sin(1) * 1e-6, rel=1e-3)  # -π A F₁ sin φ
    a = analyze_cycles(rec, definition, contiguous=True)
    exact = [c for c in a.cycles if c.stop - c.start == 200]
    assert len(exact) >= 7
    for c in exact:
        assert c.work == pytest.approx(period, rel=1e-12)


def test_t2t_splits_are_troughs_half_a_cycle_from_the_peaks(workloop):
    from scipy import signal

    t2t, p2p = workloop.cycle_bounds("t2t"), workloop.cycle_bounds("p2p")
    half = 1e4 / 28 / 2
    for (a, _), (b, _) in zip(t2t[1:-1], p2p[1:-1], strict=False):
        assert abs(abs(b - a) - half) < 5
    b, a = signal.butter(2, 0.05)
    peaks = find_peaks_runs(signal.filtfilt(b, a, workloop.length), 88)
    # a cycle starts after its split: each rise's start, then the end of the last fall
    assert [start for start, _ in t2t] == [s + 1 for _, s, _ in peaks]
    assert t2t[-1][1] == peaks[-1][2] + 1
    # pracma::findpeaks (2.4.2) on the R-smoothed length gave (210, 101, 387), ...,
    # (2278, 2172, 2369): 1-based, so one more than hybridloop's 0-based indices
    theirs = workloopr_peaks(workloop)
    assert theirs[0] == (209, 100, 386) and theirs[-1] == (2277, 2171, 2368)
    assert len(theirs) == 7


def test_workloop_ddf_default_mean_leaves_out_the_return_to_rest(workloop):
    a = analyze_cycles(workloop, "p2p")
    assert [c.index for c in a.cycles] == [1, 2, 3, 4, 5]
    assert [(c.index, c.stop - c.start) for c in a.excluded] == [(6, 281)]
    all_six = analyze_cycles(workloop, "p2p", tuple(range(1, 7)))
    assert a.excluded[0].work / a.cycles[4].work == pytest.approx(2.16, abs=0.01)
    assert a.mean_work == pytest.approx(0.002600967, abs=5e-10)  # cycles 1-5 (docs)
    assert all_six.mean_work == pytest.approx(0.003359872, abs=5e-10)  # keep 1:6, docs
    assert [c.index for c in analyze_cycles(workloop, "lo").cycles] == [1, 2, 3, 4, 5, 6]


def test_non_contiguous_keep_and_its_parser(workloop):
    assert parse_keep("2:4") == (2, 3, 4) and parse_keep("2,4") == (2, 4)
    assert parse_keep(" 1, 3:5 ") == (1, 3, 4, 5) and parse_keep("") is None
    for bad in ("4-6", "0", "3:2", "a", "2,"):
        with pytest.raises(HybridloopError, match=f"^--keep: .*{bad!r}") as cli_error:
            parse_keep(bad, "--keep")
        assert not isinstance(cli_error.value, ScenarioError)
        with pytest.raises(ScenarioError, match=f"^key 'data.keep': .*{bad!r}"):
            parse_keep(bad, "data.keep")
    assert workloop.analyze("lo", "1,3:5").cycles == analyze_cycles(workloop, "lo",
                                                                     (1, 3, 4, 5)).cycles
    picked = analyze_cycles(workloop, "lo", (2, 4))
    run = analyze_cycles(workloop, "lo", (2, 3, 4))
    assert [c.work for c in picked.cycles] == [run.cycles[0].work, run.cycles[2].work]
    with pytest.raises(DataFileError, match="cycle\\(s\\) 9 requested but the recording "
                       "has 6 complete lo cycles"):
        analyze_cycles(workloop, "lo", (2, 9))


def test_peaks_near_the_ends_of_a_recording():
    """A sine below zero that starts at L0 and stops at a trough, with its motion running
    to both ends: SciPy's smoothing (hybridloop) finds every peak of the sine; R's
    zero-padded one (workloopR) pulls the ends toward zero and loses the first and the
    last (documented in docs/workloopr.md)."""
    fs, f = 10_000.0, 28.0
    n = int(round(6.5 * fs / f))
    rec = _sine(fs, f, n, offset=-5.0)
    truth = [int(round((0.25 + k) * fs / f)) - 1 for k in range(7)]  # sin peaks, 0-based
    b, a = __import__("scipy.signal", fromlist=["butter"]).butter(2, 0.05)
    smooth = __import__("scipy.signal", fromlist=["filtfilt"]).filtfilt(b, a, rec.length)
    ours = [p for p, _, _ in find_peaks_runs(smooth, int(0.25 * fs / f) - 1)]
    theirs = [p for p, _, _ in workloopr_peaks(rec)]
    assert len(ours) == 7 and all(abs(p - q) <= 1 for p, q in zip(ours, truth, strict=True))
    assert theirs == ours[1:-1]


def test_csv_fast_reader_equals_the_row_by_row_values(tmp_path):
    path = DATA / "twitch_csv" / "twitch004.ddf.csv"
    rec = read_csv(path)
    rows = [line.split(",") for line in path.read_text().splitlines()[1:] if line.strip()]
    assert rec.time.size == len(rows)
    assert np.array_equal(rec.force, [float(r[2]) for r in rows])
    quoted = tmp_path / "quoted.csv"
    quoted.write_text('"time","length","force"\n"0.001",1,2\n0.002,"1.5",3\n\n0.003,2,4\n')
    assert np.array_equal(read_csv(quoted).length, [1.0, 1.5, 2.0])
    short = tmp_path / "short.csv"
    short.write_text("time,length,force\n0.001,1,2\n0.002,1\n")
    with pytest.raises(DataFileError, match=r"short\.csv:3: expected 3 cells, got 2"):
        read_csv(short)


def test_analyze_folder_pattern_sort_and_tables(tmp_path, capsys):
    from hybridloop.cli.main import cli

    code = cli(["analyze", str(TRIALS), "--pattern", "0[34]*.ddf", "--cycles", "p2p",
                "--keep", "2:4", "--json", "--tables", "--out", str(tmp_path), "--no-figures",
                "--sort-by", "time", "--run-times", str(TRIALS / "ddfmtimes.csv")])
    entries = json.loads(capsys.readouterr().out)
    assert code == 0 and [Path(e["file"]).name for e in entries] == ["03_6pulse.ddf",
                                                                      "04_4pulse.ddf"]
    assert entries[0]["derived"]["seconds_from_first_trial"] == 0.0
    assert entries[1]["derived"]["seconds_from_first_trial"] > 0.0
    table = np.genfromtxt(entries[1]["table"], delimiter=",", names=True)
    cycle2 = table[table["cycle"] == 2]
    assert np.nanmean(cycle2["inst_power"]) == pytest.approx(
        entries[1]["cycles"][0]["net_power_workloopR"], rel=1e-9)
    assert cli(["analyze", str(TRIALS), "--pattern", "*.nothing", "--no-figures"]) == 2
    assert "no file matches '*.nothing' (--pattern)" in capsys.readouterr().err


def test_metadata_lists_the_folder_oldest_first(capsys):
    from hybridloop.cli.main import cli

    assert cli(["analyze", str(DATA), "--metadata"]) == 0
    rows = json.loads(capsys.readouterr().out)
    names = sorted(r["name"] for r in rows)
    assert names == sorted(["workloop.ddf", "twitch.ddf", "tetanus.ddf", "01_4pulse.ddf",
                            "02_2pulse.ddf", "03_6pulse.ddf", "04_4pulse.ddf",
                            "bad_units.ddf", "invalid_exp.ddf", "non-numeric.ddf"])
    assert [r["mtime"] for r in rows] == sorted(r["mtime"] for r in rows)
    assert all(r["size"] == Path(r["path"]).stat().st_size for r in rows)


def test_bench_recording_has_the_work_of_its_closed_form(tmp_path):
    from hybridloop.cli.bench.analyze import AMPLITUDE, FREQUENCY, RATE, synthetic_csv

    path = tmp_path / "bench.csv"
    synthetic_csv(path, 40_000)
    a = analyze_cycles(read_csv(path), "lo", contiguous=True)  # closed loops
    periods = 40_000 / (RATE / FREQUENCY)
    # one peak per period, so periods − 1 lo cycles; the last runs on to the last peak
    # (1.25 periods) and is not whole
    assert len(a.cycles) == round(periods) - 2 and [c.index for c in a.excluded] == [111]
    expected = -np.pi * AMPLITUDE * 800 * np.sin(2.0) * 1e-6  # -π A F₁ sin φ, mm·mN → J
    assert a.mean_work == pytest.approx(expected, rel=0.003)
