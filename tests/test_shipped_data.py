"""The data files of the shipped scenarios ship with the package (issue 21, item 5).

Every file a shipped scenario names (any string value of the scenario that is a file
beside it) lies inside ``scenarios/`` (so it is package data, not a fixture of a source
checkout), and a wheel built by ``pip wheel`` holds it; the scenario validates from a
folder outside the checkout with the unpacked wheel as the only hybridloop.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from hybridloop.scenario.load import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
NETWORK = ("NewConnectionError", "Could not find a version", "Temporary failure in name "
           "resolution", "No matching distribution")


def _strings(value) -> list[str]:
    if isinstance(value, str):
        return [value]
    if isinstance(value, dict):
        return [s for v in value.values() for s in _strings(v)]
    if isinstance(value, list | tuple):
        return [s for v in value for s in _strings(v)]
    return []


def _named_files(path: Path) -> list[Path]:
    """Files a scenario names, resolved against its folder (any string value that is one)."""
    scenario = load_scenario(path)
    return sorted({(path.parent / s).resolve() for s in _strings(scenario.data)
                   if s and (path.parent / s).is_file()})


SHIPPED = sorted(SCENARIOS.rglob("*.toml"))
WITH_DATA = {p: _named_files(p) for p in SHIPPED}


def test_the_examples_that_read_recordings_name_their_files():
    names = {p.relative_to(SCENARIOS).with_suffix("").as_posix(): len(f)
             for p, f in WITH_DATA.items() if f}
    assert names == {"examples/workloopR_duration": 5, "examples/recorded_flowchart": 6,
                     "examples/own_recordings/flowchart": 4,
                     "examples/own_recordings/leave_one_out": 6,
                     "examples/fit_meanfield": 3}


@pytest.mark.parametrize("path", [p for p, f in WITH_DATA.items() if f],
                         ids=lambda p: p.stem)
def test_every_named_file_is_package_data(path):
    for file in WITH_DATA[path]:
        assert file.is_relative_to(SCENARIOS.resolve()), f"{path.name} reads {file}"


@pytest.mark.slow
def test_a_wheel_holds_the_data_and_the_scenario_runs_from_another_folder(tmp_path):
    source, wheels = tmp_path / "source", tmp_path / "wheels"
    skip = shutil.ignore_patterns("__pycache__", "*.pyc")
    for part in ("hybridloop", "kernels", "scenarios"):  # pip builds in the tree it is given
        shutil.copytree(ROOT / part, source / part, ignore=skip)
    for part in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / part, source / part)
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q",
                            str(source), "-w", str(wheels)], capture_output=True, text=True,
                           timeout=600)
    if build.returncode and any(n in build.stderr + build.stdout for n in NETWORK):
        pytest.skip("pip could not fetch the build backend (no network)")
    assert build.returncode == 0, build.stderr[-2000:]
    (wheel,) = wheels.glob("hybridloop-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
        assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names), "no LICENSE"
        for file in (f for files in WITH_DATA.values() for f in files):
            inside = "hybridloop/scenarios/" + file.relative_to(SCENARIOS.resolve()).as_posix()
            assert inside in names, inside
        archive.extractall(tmp_path / "site")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site")}
    probe = subprocess.run([sys.executable, "-c", "import hybridloop; print(hybridloop.__file__)"],
                           cwd=elsewhere, env=env, capture_output=True, text=True, timeout=120)
    assert Path(probe.stdout.strip()).is_relative_to(tmp_path / "site"), probe
    for name in ("examples/workloopR_duration", "examples/recorded_flowchart"):
        done = subprocess.run([sys.executable, "-m", "hybridloop", "validate", name],
                              cwd=elsewhere, env=env, capture_output=True, text=True,
                              timeout=300)
        assert done.returncode == 0, done.stderr
        assert f"{name}: ok" in done.stdout and "data files read" in done.stdout
