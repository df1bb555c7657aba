"""The command line: exit codes, one-line errors, run folders that appear only when complete."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from hybridloop.cli.main import cli

ROOT = Path(__file__).resolve().parents[1]
FIG3B = ROOT / "scenarios" / "paper" / "fig3b_shape_space.toml"


def test_bad_scenario_exits_2_without_traceback_and_leaves_no_folder(tmp_path: Path):
    bad = ROOT / "tests" / "scenarios" / "invalid" / "core-negative-omega.toml"
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "hybridloop", "run", str(bad), "--out", str(out)],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1 and "length.omega" in proc.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_bad_override_exits_2(tmp_path: Path, capsys):
    code = cli(["run", str(FIG3B), "--out", str(tmp_path / "r"), "--set", "analysis.n=0"])
    assert code == 2
    assert "analysis.n" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_run_writes_a_complete_folder(tmp_path: Path):
    out = tmp_path / "fig3b"
    assert cli(["run", str(FIG3B), "--out", str(out), "--quiet", "--set", "analysis.n=3"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in ("scenario", "version", "seed", "runs", "comparisons", "figures", "timing"):
        assert key in summary
    assert all((out / f).is_file() for f in summary["figures"])
    assert "\nn = 3\n" in (out / "scenario.toml").read_text()
    # the closed form w_n = w0 + w' + w'' matches the integrated loops to O(1/8192)
    assert summary["metrics"]["max_abs_w_net_error"] < 2e-3
    assert [p.name for p in tmp_path.iterdir()] == ["fig3b"], "no temporary folder left"


def test_existing_out_is_refused_unless_overwrite(tmp_path: Path, capsys):
    out = tmp_path / "r"
    out.mkdir()
    assert cli(["run", str(FIG3B), "--out", str(out), "--quiet"]) == 2
    assert "exists" in capsys.readouterr().err


def test_validate_and_list(capsys):
    assert cli(["validate", str(FIG3B)]) == 0
    bad = ROOT / "tests" / "scenarios" / "invalid" / "core-malformed.toml"
    assert cli(["validate", str(FIG3B), str(bad)]) == 2
    assert cli(["list"]) == 0
    assert "paper/fig3b_shape_space" in capsys.readouterr().out


def test_version():
    with pytest.raises(SystemExit) as info:
        cli(["--version"])
    assert info.value.code == 0


def test_run_by_shipped_name(tmp_path: Path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli(["run", "paper/fig3c_maxwell", "--quiet"]) == 0
    assert (tmp_path / "runs" / "fig3c_maxwell" / "figures" / "maxwell_traversal.png").is_file()
    assert cli(["run", "paper/fig3c_maxwell", "--quiet"]) == 0
    assert (tmp_path / "runs" / "fig3c_maxwell-2").is_dir(), "a default run never replaces one"
