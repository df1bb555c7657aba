"""``analyze`` reports the cycle-to-cycle spread of work and power beside their mean: the
sample standard deviation (ddof = 1) of the kept cycles and its standard error, checked
against the per-cycle values it prints."""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

import pytest

from hybridloop.cli.main import cli

ROOT = Path(__file__).resolve().parents[1]
TRIAL = ROOT / "scenarios" / "examples" / "own_recordings" / "trials" / "03_onset120.csv"


def test_the_spread_is_the_standard_deviation_of_the_kept_cycles(tmp_path, capsys):
    cli(["analyze", str(TRIAL), "--json", "--out", str(tmp_path)])
    entry = json.loads(capsys.readouterr().out)[0]
    work = [c["work"] for c in entry["cycles"]]
    power = [c["net_power"] for c in entry["cycles"]]
    assert len(work) >= 2
    assert entry["work_sd"] == pytest.approx(statistics.stdev(work), rel=1e-12)
    assert entry["work_sem"] == pytest.approx(statistics.stdev(work) / math.sqrt(len(work)),
                                              rel=1e-12)
    assert entry["net_power_sd"] == pytest.approx(statistics.stdev(power), rel=1e-12)
    assert entry["net_power_sem"] == pytest.approx(entry["net_power_sd"] / math.sqrt(len(power)),
                                                   rel=1e-12)
    cli(["analyze", str(TRIAL), "--out", str(tmp_path)])
    mean = next(line for line in capsys.readouterr().out.splitlines() if " mean " in line)
    assert f"SD {entry['work_sd']:.3e} J" in mean and f"over {len(work)} cycles" in mean


def test_one_kept_cycle_has_no_spread(tmp_path, capsys):
    cli(["analyze", str(TRIAL), "--json", "--keep", "1", "--out", str(tmp_path)])
    entry = json.loads(capsys.readouterr().out)[0]
    assert entry["work_sd"] is None and entry["net_power_sem"] is None
