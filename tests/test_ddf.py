"""The DMC .ddf reader: header, calibration, protocol, data; malformed files name the line.

Reference column sums are those published by workloopR for its example files (Time =
sample/fs starting at 1/fs; Position mm, Force mN, Stim 0/1); workloopR keeps the all-zero
row DMC writes after the last sample, so the sums are taken with ``drop_artefact=False``.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from hybridloop import DataFileError
from hybridloop.data.ddf import read_ddf
from hybridloop.data.read import read_recording
from hybridloop.data.recording import read_csv

DATA = Path(__file__).resolve().parent / "data"


def test_workloop_header_calibration_and_protocol():
    rec = read_ddf(DATA / "workloop.ddf")
    assert rec.kind == "workloop"
    assert rec.sample_rate == 10000.0
    assert rec.units == {"time": "s", "length": "mm", "force": "mN"}
    assert (rec.cycle_frequency, rec.amplitude) == (28.0, 3.15)
    assert rec.stimulus_train == {"offset": 0.012, "frequency": 300.0, "width": 0.2,
                                  "pulses": 4.0, "cycle_frequency": 28.0}
    assert [s.action for s in rec.protocol] == ["Stimulus-Train", "Sine Wave",
                                                "Stimulus-Train", "Stop"]
    assert len(rec) == 3243  # 3244 rows less the trailing all-zero row
    # README: the first stimulus sample is 121 (0-based), time (k + 1)/fs
    assert np.flatnonzero(rec.stimulus)[0] == 121
    assert rec.time[121] == pytest.approx(0.0122)


@pytest.mark.parametrize(("name", "sums"), [
    ("workloop.ddf", (526.339, 1622.828, 3267965.8, 48)),
    ("twitch.ddf", (800.6001, -24008.8626, 950311.572, 2)),
])
def test_column_sums_match_workloopR(name, sums):
    rec = read_ddf(DATA / name, drop_artefact=False)
    got = rec.column_sums()
    for value, printed in zip((got["time"], got["length"], got["force"], got["stimulus"]),
                              sums, strict=True):
        decimals = len(repr(float(printed)).split(".")[1]) if "." in repr(printed) else 0
        assert round(value, decimals) == pytest.approx(printed, abs=1e-12)


def test_dropping_the_artefact_row_changes_only_the_time_sum():
    full = read_ddf(DATA / "workloop.ddf", drop_artefact=False)
    clean = read_ddf(DATA / "workloop.ddf")
    assert len(full) == len(clean) + 1
    a, b = full.column_sums(), clean.column_sums()
    assert a["length"] == pytest.approx(b["length"]) and a["force"] == pytest.approx(b["force"])
    assert a["time"] - b["time"] == pytest.approx(len(full) / 1e4)


def test_twitch_csv_equals_twitch_ddf():
    ddf = read_ddf(DATA / "twitch.ddf")
    table = read_csv(DATA / "twitch_csv" / "twitch004.ddf.csv")
    n = len(ddf)
    assert np.allclose(table.time[:n], ddf.time) and np.allclose(table.force[:n], ddf.force)
    assert np.allclose(table.length[:n], ddf.length)


def test_first_line_is_checked(tmp_path):
    other = tmp_path / "other.ddf"
    other.write_text("Some Other Instrument v2\nSample Frequency (Hz): 10\n")
    with pytest.raises(DataFileError, match=r"other\.ddf:1: not a DMC data file"):
        read_ddf(other)


def test_unknown_stimulus_action_is_an_error_naming_line_17():
    with pytest.raises(DataFileError, match=r"invalid_exp\.ddf:17: unknown stimulus action "
                                            r"'Stimulus-Strange'"):
        read_ddf(DATA / "bad" / "invalid_exp.ddf")


def test_non_standard_units_warn_naming_the_units_line():
    with pytest.warns(UserWarning, match=r"bad_units\.ddf:8: non-standard units \(length in "
                                         r"'inch', force in 'G'"):
        rec = read_ddf(DATA / "bad" / "bad_units.ddf")
    assert rec.units["length"] == "inch"
    assert rec.si_factors() == (0.0254, 1e-3)  # inch is known; 'G' is taken as mN


def test_non_numeric_cell_in_an_unused_channel_warns_naming_line_26():
    with pytest.warns(UserWarning, match=r"non-numeric\.ddf:26: non-numeric cell '\"a\"' in "
                                         r"unused channel AI5"):
        rec = read_ddf(DATA / "bad" / "non-numeric.ddf")
    assert len(rec) == 1


def _edited(tmp_path: Path, line: int, old: str, new: str) -> Path:
    lines = (DATA / "workloop.ddf").read_text().splitlines()
    assert old in lines[line - 1]
    lines[line - 1] = lines[line - 1].replace(old, new, 1)
    path = tmp_path / "edited.ddf"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_non_numeric_force_cell_is_an_error_naming_line_and_column(tmp_path):
    path = _edited(tmp_path, 26, "0.609743", "n/a")
    with pytest.raises(DataFileError, match=r"edited\.ddf:26: column AI1: expected a number, "
                                            r"got 'n/a'"):
        read_ddf(path)


def test_short_data_row_is_an_error_naming_the_line(tmp_path):
    path = _edited(tmp_path, 40, "\t0.000000\t0", "")
    with pytest.raises(DataFileError, match=r"edited\.ddf:40: expected 12 tab-separated cells"):
        read_ddf(path)


def test_bad_sample_frequency_and_protocol_parameters_name_their_lines(tmp_path):
    with pytest.raises(DataFileError, match=r":2: sample frequency: expected a number"):
        read_ddf(_edited(tmp_path, 2, "10000", "ten kHz"))
    with pytest.raises(DataFileError, match=r":18: Sine Wave expects 3 parameters"):
        read_ddf(_edited(tmp_path, 18, "28,3.15,6", "28,3.15"))


def test_csv_without_time_and_length_names_line_1():
    with pytest.raises(DataFileError, match=r"manual_import\.csv:1: header lacks column\(s\) "
                                            r"time, length"):
        read_recording(DATA / "bad" / "manual_import.csv")


def test_csv_units_are_options(tmp_path):
    path = tmp_path / "loop.csv"
    path.write_text("time,length,force,stimulus\n0,0.0,1.0,0\n2,0.1,2.0,1\n4,0.2,3.0,0\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a unit of the table is converted without a word
        rec = read_csv(path, time_unit="ms", length_unit="cm", force_unit="N")
    assert np.allclose(rec.time, [0.0, 0.002, 0.004]) and rec.sample_rate == pytest.approx(500)
    assert rec.si_factors() == (1e-2, 1.0)
    bad = tmp_path / "bad.csv"
    bad.write_text("time,length,force\n0,1,2\n1,x,3\n")
    with pytest.raises(DataFileError, match=r"bad\.csv:3: column 'length': expected a number"):
        read_csv(bad)
