"""``hybridloop analyze DIR``: run times and the time correction only when asked (issue 21).

The trials are workloopR's duration trials, copied with modification times 8 ms apart in
file order (what a copy or a clone leaves): no correction without ``--time-correct``; with
``--run-times mtime`` the close times are flagged; with the run times of ``ddfmtimes.csv``
the corrected works are workloopR's published ``time_correct`` output.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

from hybridloop.cli.main import cli

DATA = Path(__file__).resolve().parent / "data"
TRIALS = DATA / "wl_duration_trials"
REF = json.loads((DATA / "workloopR_reference.json").read_text())
NAMES = ("01_4pulse.ddf", "02_2pulse.ddf", "03_6pulse.ddf", "04_4pulse.ddf")
BASE = ["--cycles", "p2p", "--keep", "2:4", "--no-figures"]


@pytest.fixture
def copied(tmp_path) -> Path:
    """The four trials with modification times 8 ms apart, in file order."""
    folder = tmp_path / "trials"
    folder.mkdir()
    start = 1_797_000_000.0
    for k, name in enumerate(NAMES):
        shutil.copy(TRIALS / name, folder / name)
        os.utime(folder / name, (start + 0.008 * k, start + 0.008 * k))
    return folder


def _json(argv, capsys):
    assert cli([*argv, "--json"]) == 0
    out, err = capsys.readouterr()
    return json.loads(out), err


def test_no_correction_and_no_run_times_unless_asked(copied, capsys):
    entries, err = _json(["analyze", str(copied), *BASE], capsys)
    assert [Path(e["file"]).name for e in entries] == list(NAMES)
    for e in entries:
        assert e["run_times"] is None and e["time_correction"] is None
        assert "derived" not in e and "time" not in e
        assert not any("time_corrected" in key for key in e)
    six = entries[2]
    assert six["mean_work"] < 0  # measured, and nothing else claims another sign
    assert float(REF["duration_trials_p2p_2_4"]["mean_work"][2]) == pytest.approx(
        six["mean_work"], abs=1e-10)
    assert "warning" not in err
    assert cli(["analyze", str(copied), *BASE]) == 0
    text = capsys.readouterr().out
    assert "time correction: none (no run times" in text
    assert "corr. work" not in text and "run order:" not in text and "(derived" not in text


def test_modification_times_only_by_name_and_flagged_when_close(copied, capsys):
    entries, err = _json(["analyze", str(copied), *BASE, "--run-times", "mtime"], capsys)
    seconds = [e["derived"]["seconds_from_first_trial"] for e in entries]
    assert seconds == pytest.approx([0.0, 0.008, 0.016, 0.024], abs=1e-5)
    assert [e["derived"]["run_index"] for e in entries] == [0, 1, 2, 3]
    assert all(e["run_times"] == "mtime" and e["time_correction"] is None for e in entries)
    assert all("time_corrected_mean_work" not in e["derived"] for e in entries)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hybridloop: warning: --run-times mtime: 3 ")
    assert "less than 1 s apart" in lines[0] and "unlikely run times" in lines[0]
    assert cli(["analyze", str(copied), *BASE, "--run-times", "mtime"]) == 0
    text = capsys.readouterr().out
    assert "time correction: none (pass --time-correct to apply one)" in text
    assert "run times from the files' modification times" in text


def test_the_correction_when_asked_says_what_it_did_and_from_what(copied, capsys):
    table = str(TRIALS / "ddfmtimes.csv")
    argv = ["analyze", str(copied), *BASE, "--run-times", table, "--time-correct"]
    entries, err = _json(argv, capsys)
    ref = REF["duration_trials_p2p_2_4"]
    for e, printed in zip(entries, ref["time_corrected_work"], strict=True):
        digits = len(printed.split(".")[1])
        assert round(e["derived"]["time_corrected_mean_work"], digits) == pytest.approx(
            float(printed), abs=10.0 ** -digits)
        record = e["time_correction"]
        assert record["run_times"] == table and "time_correct" in record["method"]
        assert record["order"] == list(NAMES)
    assert entries[0]["derived"]["seconds_from_first_trial"] == 0.0
    assert "warning" not in err  # run times from a table are not flagged
    assert cli(argv) == 0
    text = capsys.readouterr().out
    assert "time correction: linear drift" in text
    assert f"run times from --run-times {table}" in text
    assert "* derived, not measured" in text
    rows = [line.split() for line in text.splitlines() if line.startswith("0")]
    summary = [row for row in rows if len(row) == 11]  # file, f, amp., ..., corr. power
    assert [row[0] for row in summary] == list(NAMES)
    assert [row[6] for row in summary] == ["0.0", "182.0", "457.0", "639.0"]  # s from first


def test_mtime_correction_is_applied_only_with_the_flag(copied, capsys):
    entries, _ = _json(["analyze", str(copied), *BASE, "--run-times", "mtime",
                        "--time-correct"], capsys)
    assert all(e["time_correction"]["run_times"] == "mtime" for e in entries)
    corrected = [e["derived"]["time_corrected_mean_work"] for e in entries]
    assert corrected[0] == pytest.approx(entries[0]["mean_work"], rel=1e-12)
    assert corrected[3] == pytest.approx(entries[0]["mean_work"], rel=1e-9)  # last → first
