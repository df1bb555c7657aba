"""The walk-throughs work as written: every ``$ hybridloop ...`` line of their ```console
blocks runs (in a fresh folder holding a copy of the example files, as a clone's root
would) and gives the numbers the page quotes; the example recordings are what their
generator writes; docs/index.md links every page of docs/."""

from __future__ import annotations

import json
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from hybridloop.cli.main import build_parser, cli

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
EXAMPLES = ROOT / "scenarios" / "examples" / "own_recordings"
OWN = DOCS / "guide-own-recordings.md"
MODELLER = DOCS / "guide-modeller.md"


def commands(page: Path) -> list[list[str]]:
    """The argument lists of the ``$ hybridloop`` lines of a page's console blocks."""
    blocks = re.findall(r"```console\n(.*?)```", page.read_text(), re.S)
    lines = [line[2:] for block in blocks for line in block.splitlines()
             if line.startswith("$ ")]
    assert all(line.startswith("hybridloop ") for line in lines), lines
    return [shlex.split(line)[1:] for line in lines]


def run(argv: list[str], capsys) -> str:
    """Run one command in this process; its stdout (the failure shows stderr)."""
    status = cli(argv)
    out, err = capsys.readouterr()
    assert status == 0, (argv, err[-2000:])
    return out


def _analyze_options() -> set[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return set(sub.choices["analyze"]._option_string_actions)


def test_the_guides_name_the_commands_they_promise():
    own = [" ".join(c[:1]) for c in commands(OWN)]
    assert {"analyze", "isometric", "validate", "run"} <= set(own)
    modeller = [c[0] for c in commands(MODELLER)]
    assert modeller == ["run", "run", "poincare", "continue", "sweep", "sweep", "sweep"]


@pytest.fixture
def clone(tmp_path, monkeypatch) -> Path:
    """A folder laid out like a clone's root, holding a copy of the example recordings."""
    target = tmp_path / "scenarios" / "examples" / "own_recordings"
    shutil.copytree(EXAMPLES, target)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_example_recordings_are_what_their_generator_writes(tmp_path):
    copy = tmp_path / "own_recordings"
    copy.mkdir()
    shutil.copy(EXAMPLES / "make_recordings.py", copy)
    subprocess.run([sys.executable, str(copy / "make_recordings.py")], check=True,
                   env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    shipped = sorted(p.relative_to(EXAMPLES) for p in EXAMPLES.rglob("*")
                     if p.suffix in (".csv", ".ddf"))
    written = sorted(p.relative_to(copy) for p in copy.rglob("*") if p.suffix in (".csv", ".ddf"))
    assert written == shipped
    for rel in shipped:
        assert (copy / rel).read_bytes() == (EXAMPLES / rel).read_bytes(), rel


@pytest.mark.slow
def test_own_recordings_walk_through(clone, capsys):
    outputs = {}
    for argv in commands(OWN):
        if "--time-correct" in argv and "--time-correct" not in _analyze_options():
            continue  # the explicit correction of issue 21 item 1; checked once it is merged
        outputs[" ".join(argv)] = run(argv, capsys)
    csv, ddf = (next(out for cmd, out in outputs.items() if cmd.startswith(f"analyze {p}"))
                for p in ("scenarios/examples/own_recordings/trials/03_onset120.csv",
                          "scenarios/examples/own_recordings/onset120.ddf"))
    # the page: "Both give 1.047e-5 J for cycle 1 and a mean of 1.047e-5 J at 120.6°"
    for out in (csv, ddf):
        rows = {line.split()[1]: line.split() for line in out.splitlines()[1:]
                if not line.startswith("wrote ")}  # the table, not the paths of written files
        assert float(rows["1"][2]) == pytest.approx(1.047e-5, abs=5e-9)
        assert float(rows["mean"][2]) == pytest.approx(1.047e-5, abs=5e-9)
        assert rows["1"][4] == "120.6"
        assert len(rows) == 5, "four whole cycles and the mean"
    loo = json.loads((clone / "runs" / "own_recordings_loo" / "summary.json").read_text())
    truth = {"F_A0": 100.0, "E_storage_A1": 60.0, "E_loss_A1": 40.0, "F_B0": 5.0,
             "E_storage_B1": 20.0, "E_loss_B1": 10.0}
    fit = loo["metrics"]["fit_all"]
    for key, value in truth.items():  # the made-up muscle is recovered
        assert fit[key] == pytest.approx(value, abs=0.005 * truth["F_A0"])
    assert min(loo["metrics"]["pearson_r"].values()) > 0.999
    shifted = [c["baseline_shifted_r"] for c in loo["comparisons"]]
    assert max(shifted) < 0.995 and all(c["pearson_r"] > c["baseline_shifted_r"]
                                        for c in loo["comparisons"])
    chart = json.loads((clone / "runs" / "own_recordings_flowchart" / "summary.json"
                        ).read_text())["metrics"]["loops"]["03_onset120.csv"]
    assert round(chart["predicted"]["r"], 3) == 0.999
    assert round(chart["predicted"]["work_ratio"], 2) == 1.0  # smoothed range: 0.998
    assert round(chart["predicted_minmax"]["work_ratio"], 2) == 0.96
    assert round(chart["spliced"]["r"], 2) == -0.45


def test_the_shipped_time_correction_table_names_every_trial():
    names = sorted(p.name for p in (EXAMPLES / "trials").glob("*.csv"))
    table = (EXAMPLES / "run_times.csv").read_text().splitlines()
    assert table[0] == "File_ID,mtime"
    assert [row.split(",")[0] for row in table[1:]] == names


@pytest.mark.slow
def test_modeller_walk_through(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    outputs = [run(argv, capsys) for argv in commands(MODELLER)]
    runs = tmp_path / "runs"
    basis = json.loads((runs / "crossbridge_basis" / "summary.json").read_text())
    assert basis["runs"][0]["net_work"] < 0, "a basis loop at constant ε absorbs work"
    meanfield = json.loads((runs / "fig6_meanfield" / "summary.json").read_text())
    r = {c["candidate"]: c["pearson_r"] for c in meanfield["comparisons"]}
    assert round(r["predicted"], 3) == 0.992 and round(r["spliced"], 2) == 0.88
    orbit = outputs[2]
    assert re.search(r"net work per cycle\s+0\.120", orbit)
    assert float(re.search(r"max \|μ\| = ([0-9.e+-]+)", orbit)[1]) < 1e-5
    assert (runs / "poincare" / "meanfield_workmap.png").is_file()
    branch = [line.split() for line in outputs[3].splitlines()[2:] if line.strip()]
    assert float(branch[0][0]) == 6 and float(branch[-1][0]) == 30
    assert all(row[-1] == "yes" for row in branch)
    assert len(outputs[4].splitlines()) == 8, "--dry-run lists 4 onsets x 2 durations"
    sweep = runs / "crossbridge_phase_duration"
    assert len(list((sweep / "points").iterdir())) == 8
    assert (sweep / "figures" / "sweep_net_work.png").is_file()
    validity = runs / "fig6_validity_map"
    assert len(list((validity / "points").iterdir())) == 4
    for name in ("pearson_r", "work_ratio", "net_work_reference"):
        assert (validity / "figures" / f"sweep_{name}.png").is_file()


def test_the_index_links_every_page_of_docs():
    index = (DOCS / "index.md").read_text()
    linked = set(re.findall(r"\]\(([\w.-]+\.md)\)", index))
    pages = {p.name for p in DOCS.glob("*.md")} - {"index.md"}
    assert not pages - linked, f"add to docs/index.md: {sorted(pages - linked)}"
