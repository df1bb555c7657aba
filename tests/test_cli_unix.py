"""The command line as a Unix tool: progress without a terminal, arch precedence, shipped
names found from any folder with their data, analyze's figure names."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from hybridloop import HybridloopError, load_scenario
from hybridloop.cli.main import cli
from hybridloop.core.progress import Progress
from hybridloop.core.runtime import scenario_arch

ROOT = Path(__file__).resolve().parents[1]


def test_progress_lines_give_counts_so_an_early_stop_is_no_stall(capsys):
    with Progress().task("T = 10: pulse train", total=12) as advance:
        for _ in range(5):
            advance()
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "T = 10: pulse train: 1 of at most 12 (0%)"
    assert err[-1] == "T = 10: pulse train: 5 of at most 12 (40%)"


def test_environment_arch_wins_over_the_file(monkeypatch):
    s = load_scenario(ROOT / "scenarios" / "examples" / "crossbridge_basis.toml",
                      ["run.arch=cuda"])
    monkeypatch.delenv("HYBRIDLOOP_ARCH", raising=False)
    assert scenario_arch(s) == "cuda"
    monkeypatch.setenv("HYBRIDLOOP_ARCH", "cpu")
    assert scenario_arch(s) == "cpu"
    monkeypatch.setenv("HYBRIDLOOP_ARCH", "bogus")
    with pytest.raises(HybridloopError, match="HYBRIDLOOP_ARCH: expected one of"):
        scenario_arch(s)


@pytest.fixture
def installed_copy(tmp_path, monkeypatch):
    """The shipped scenarios as a wheel installs them (their data folders included)."""
    root = tmp_path / "site-packages" / "hybridloop" / "scenarios"
    shutil.copytree(ROOT / "scenarios", root, ignore=shutil.ignore_patterns("*.py*"))
    monkeypatch.setattr("hybridloop.scenario.shipped.scenario_root", lambda: root)
    return root


def test_an_installed_copy_finds_its_data_from_any_folder(installed_copy, tmp_path,
                                                          monkeypatch, capsys):
    from hybridloop.scenario.shipped import find_scenario

    monkeypatch.chdir(tmp_path)  # outside the checkout: the package data serve
    assert find_scenario("examples/workloopR_duration") == (
        installed_copy / "examples" / "workloopR_duration.toml")
    assert cli(["list"]) == 0
    listed = capsys.readouterr().out
    assert "examples/workloopR_duration " in listed and "needs a source checkout" not in listed
    assert cli(["validate", "examples/workloopR_duration"]) == 0
    assert "examples/workloopR_duration: ok (5 data files read)" in capsys.readouterr().out


def test_analyze_names_figures_by_stem(tmp_path, capsys):
    data = ROOT / "tests" / "data" / "wl_duration_trials"
    other = tmp_path / "again"
    other.mkdir()
    shutil.copy(data / "01_4pulse.ddf", other / "01_4pulse.ddf")
    out = tmp_path / "figs"
    assert cli(["analyze", str(data / "01_4pulse.ddf"), str(data / "02_2pulse.ddf"),
                str(other / "01_4pulse.ddf"), "--out", str(out), "--cycles", "p2p"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["01_4pulse-2.png", "01_4pulse.png",
                                                     "02_2pulse.png"]
