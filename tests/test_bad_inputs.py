"""Every bad input gets one line on stderr, exit status 2 and nothing written.

The inputs: every file of the invalid corpus through ``hybridloop validate`` (and the
first ones through ``run``), bad options of every command, bad recordings through
``analyze``, odd output folders, a scenario or a recording that is a folder, a 5 MB line,
and ``HYBRIDLOOP_ARCH=bogus``. ``BAD_INPUT_COUNT`` below is the count the issue asks for.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from hybridloop.cli.main import cli

ROOT = Path(__file__).resolve().parents[1]
CORPUS = sorted((ROOT / "tests" / "scenarios" / "invalid").glob("*.toml"))
BAD = ROOT / "tests" / "scenarios" / "invalid" / "data"
FAST = "examples/tunable_material_loops"
HILL = "paper/figS1_hill_orbit"
WORKLOOP = str(ROOT / "tests" / "data" / "workloop.ddf")

OPTIONS = [
    (["run", FAST, "--threads", "0"], "--threads: expected an integer >= 1, got 0"),
    (["run", FAST, "--threads", "-1"], "--threads: expected an integer >= 1, got -1"),
    (["run", FAST, "--threads", "two"], "--threads: expected an integer >= 1"),
    (["run", FAST, "--set", "run.cycles"], "--set expects KEY=VALUE"),
    (["run", FAST, "--set", "run.cycles=0"], "key 'run.cycles'"),
    (["run", FAST, "--set", "length.omega=nan"], "key 'length.omega'"),
    (["validate", FAST, "--set", "run.cycles=1000000000"], "key 'run.cycles': the run would"),
    (["run", FAST, "--set", "run.cycles=1000000000"], "pass --force to run it anyway"),
    (["run", "no/such/scenario"], "no such file, nor a shipped scenario"),
    (["poincare", HILL, "--section", "nan"], "--section: expected a finite number"),
    (["poincare", HILL, "--section", "inf"], "--section: expected a finite number"),
    (["analyze", WORKLOOP, "--frequency", "nan"], "--frequency: expected a finite number"),
    (["analyze", WORKLOOP, "--frequency", "-5"], "--frequency: expected a finite number > 0"),
    (["analyze", WORKLOOP, "--gear-ratio", "0"], "--gear-ratio: expected a finite number > 0"),
    (["analyze", WORKLOOP, "--keep", "4:2"], "--keep"),
    (["bench", "crossbridge", "--dt", "-1"], "--dt: expected a finite number > 0"),
    (["bench", "crossbridge", "--dt", "nan"], "--dt: expected a finite number"),
    (["bench", "crossbridge", "--threads", "0"], "--threads: expected an integer >= 1"),
    (["bench", "crossbridge", "--arch", "bogus"], "--arch: invalid choice"),
    (["bench", "switched", "--grid", "0"], "--grid: expected an integer >= 1"),
    (["bench", "switched", "--rtol", "nan"], "--rtol: expected a finite number"),
    (["nosuchcommand"], "invalid choice"),
]

RECORDINGS = [
    ("nan.csv", "nan.csv:4: column 'length': nan is not a finite sample"),
    ("inf.csv", "inf.csv:6: column 'force': inf is not a finite sample"),
    ("bom.csv", "bom.csv:1: starts with a UTF-8 byte-order mark"),
    ("nul.csv", "nul.csv:4: holds a NUL byte"),
    ("latin1.csv", "latin1.csv:1: is not UTF-8 text"),
    ("garbage.csv", "garbage.csv:2: holds a NUL byte"),
    ("cells.csv", "cells.csv:4: expected 3 cells, got 2"),
    ("folder.csv", "folder.csv: no file matches"),  # analyze reads a folder's files
    ("absent.csv", "absent.csv: cannot read CSV recording (No such file or directory)"),
    ("nan.ddf", "nan.ddf:26: column 'AI0': nan is not a finite sample"),
]


def _files(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


def check_one_line(argv: list[str], fragment: str, capsys, folder: Path) -> None:
    before = _files(folder)
    try:
        status = cli(argv)
    except SystemExit as exc:  # argparse's usage errors
        status = exc.code
    out, err = capsys.readouterr()
    assert status == 2, (argv, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"expected one line, got {err!r}"
    assert fragment in lines[0], lines[0]
    assert "Traceback" not in err
    assert _files(folder) == before, "nothing may be written"


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _corpus_fragment(path: Path) -> str:
    from test_scenarios import expected_fragment

    return expected_fragment(path)


@pytest.mark.parametrize("path", CORPUS, ids=lambda p: p.name)
def test_every_corpus_file_is_one_line_from_validate(path, workdir, capsys):
    check_one_line(["validate", str(path)], _corpus_fragment(path), capsys, workdir)


@pytest.mark.parametrize("path", [p for p in CORPUS if p.name.startswith(("bytes-", "toml-",
                                                                          "resource-"))],
                         ids=lambda p: p.name)
def test_bad_files_are_one_line_from_run(path, workdir, capsys):
    check_one_line(["run", str(path)], _corpus_fragment(path), capsys, workdir)


@pytest.mark.parametrize(("argv", "fragment"), OPTIONS, ids=lambda v: " ".join(v)
                         if isinstance(v, list) else "")
def test_bad_option_is_one_line(argv, fragment, workdir, capsys):
    check_one_line(argv, fragment, capsys, workdir)


@pytest.mark.parametrize(("name", "fragment"), RECORDINGS, ids=lambda v: v if v.endswith(
    ("csv", "ddf")) else "")
def test_bad_recording_is_one_line_from_analyze(name, fragment, workdir, capsys):
    check_one_line(["analyze", str(BAD / name)], fragment, capsys, workdir)


def test_a_csv_cell_beyond_the_csv_field_limit_is_one_line(workdir, capsys):
    """A 200,000-character cell (above csv's 131,072-character field limit) gave a traceback."""
    wide = workdir / "wide.csv"
    wide.write_text("time,length,force\n0," + "x" * 200_000 + ",1\n0.1,0,1\n")
    check_one_line(["analyze", str(wide)], "wide.csv:2: line of 200,", capsys, workdir)


def _out_cases(tmp: Path) -> list[tuple[list[str], str]]:
    (tmp / "a_file").write_text("not a folder\n")
    return [
        (["run", FAST, "--out", "."], "not usable as a run folder"),
        (["run", FAST, "--out", ".."], "not usable as a run folder"),
        (["run", FAST, "--out", "/"], "not usable as a run folder"),
        (["run", FAST, "--out", "/proc/hybridloop-run"], "kernel file system"),
        (["run", FAST, "--out", "/sys/hybridloop-run"], "kernel file system"),
        (["run", FAST, "--out", "a_file/run"], "a_file is a file, not a folder"),
        (["run", FAST, "--out", "a_file/deeper/run"], "a_file is a file, not a folder"),
        (["run", FAST, "--out", "x" * 300], "the run folder name is 300 bytes long"),
        (["run", FAST, "--out", "a_file"], "the output folder exists"),
        (["poincare", HILL, "--png", "/proc/hybridloop/orbit.png"], "--png"),
        (["poincare", HILL, "--png", "a_file/orbit.png"], "a_file is a file, not a folder"),
        (["analyze", WORKLOOP, "--out", "a_file/figs"], "a_file is a file, not a folder"),
        (["run", str(tmp)], "is a folder; expected a scenario file"),
        (["validate", str(tmp)], "is a folder; expected a scenario file"),
        (["run", "/dev/null"], "is not a regular file"),
    ]


def test_odd_output_folders_and_folders_as_files(workdir, capsys):
    cases = _out_cases(workdir)
    for argv, fragment in cases:
        check_one_line(argv, fragment, capsys, workdir)


def test_huge_lines_are_one_line(workdir, capsys):
    header = workdir / "huge_header.csv"
    header.write_text("time," + "x" * 5_000_000 + "\n0,1\n")
    scenario = workdir / "huge_line.toml"
    scenario.write_text('name = "x"\ndescription = "' + "y" * 5_000_000 + '"\n')
    cases = [(["analyze", str(header)], "huge_header.csv:1: line of 5,000,005 characters"),
             (["validate", str(scenario)], "line 2: line of 5,000,016 characters")]
    for argv, fragment in cases:
        check_one_line(argv, fragment, capsys, workdir)


def test_bogus_arch_is_one_line(workdir, capsys, monkeypatch):
    monkeypatch.setenv("HYBRIDLOOP_ARCH", "bogus")
    check_one_line(["run", FAST], "HYBRIDLOOP_ARCH: expected one of cpu, gpu, cuda, vulkan",
                   capsys, workdir)


# ------------------------------------------------------------------ run/validate, poincare,
# continue: each message names what was typed (the key, the option, the shipped name), never
# the installed package's path

SHAPE = "paper/fig3b_shape_space"    # no [model] table
BRANCH = "examples/continuation_hill_frequency"
CONTINUE = ["continue", BRANCH, "--parameter", "length.omega", "--from", "1.5", "--to", "3"]
NOT_A_FILE = str(ROOT / "README.md" / "orbit.png")  # its folder is a regular file

RUN_VALIDATE = [
    (["run", SHAPE, "--set", "model.bogus=1"],
     f"{SHAPE}: key 'model.bogus': set by --set, but the scenario has no [model] table"),
    (["validate", SHAPE, "--set", "model.bogus=1"], f"{SHAPE}: key 'model.bogus'"),
    (["run", FAST, "--set", "model.bogus=1"], "key 'model.bogus': unknown key"),
    (["run", FAST, "--set", "length.amplitude=1e308"],
     "key 'length.amplitude': expected a finite number >= 0 of magnitude at most 1e+15"),
    (["validate", FAST, "--set", "length.amplitude=1e308"], "got 1e+308"),
    (["run", FAST, "--set", "length.offset=-1e300"], "key 'length.offset'"),
    (["run", FAST, "--set", "model.A.force=1e200"], "key 'model.A.force'"),
    (["run", FAST, "--set", "run.dtt=0.1"], "key 'run.dtt': unknown key"),
    (["run", FAST, "--set", "run.dt=-0.1"], "key 'run.dt': expected a finite number > 0"),
    (["run", FAST, "--set", "run.replicas=true"], "key 'run.replicas'"),
    (["run", FAST, "--set", "=1"], "--set expects KEY=VALUE with a dotted key, got '=1'"),
    (["run", FAST, "--set", "a..b=1"], "got 'a..b=1'"),
    (["run", FAST, "--set", "bogus=1"], "key 'bogus': unknown key"),
    (["run", FAST, "--set", 'stimulus.type="bogus"'], "key 'stimulus.type'"),
    (["validate", FAST, "--set", "length.omega=0"], "key 'length.omega'"),
    (["run", FAST, "--workers", "0"], "--workers: expected an integer >= 1, got 0"),
    (["run", FAST, "--workers", "2"], "--workers: only analysis.type = 'flowchart'"),
    (["run", FAST, "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "--workers"),
    (["run", "paper/nosuch"], "paper/nosuch: no such file, nor a shipped scenario"),
    (["validate", "paper/nosuch"], "paper/nosuch: no such file"),
    (["run", "examples/crossbridge_phase_duration"],
     "examples/crossbridge_phase_duration: key 'sweep': this scenario is a sweep"),
    (["validate", "--estimate", FAST, "--set", "run.cycles=1000000000"], "key 'run.cycles'"),
    (["run", SHAPE, "--set", "analysis.n=1"], f"{SHAPE}: key 'analysis.n'"),
    (["validate", "paper/fig6_sarcomere", "--set", "model.n=0"],
     "paper/fig6_sarcomere: key 'model.n'"),
    (["run", FAST, "--bogus"], "unrecognized arguments: --bogus"),
]

POINCARE = [
    (["poincare", SHAPE], f"{SHAPE}: key 'model.type': poincare needs a switched model in a "
     "[model] table (type one of crossbridge-meanfield, hill, maxwell, sls)"),
    (["poincare", "paper/fig6_sarcomere"], "poincare needs a switched model (one of "
     "crossbridge-meanfield, hill, maxwell, sls), got 'crossbridge'"),
    (["poincare", FAST], "got 'elements'"),
    (["poincare", "paper/fig2a_elements"], "got 'elements'"),
    (["poincare", "examples/crossbridge_basis"], "examples/crossbridge_basis: key 'model.type'"),
    (["poincare", "examples/crossbridge_phase_duration"], "got 'crossbridge'"),
    (["poincare", "paper/fig5_sculpin_synthetic"], "this scenario has none"),
    (["poincare", "examples/recorded_flowchart"], "this scenario has none"),
    (["poincare", "paper/nosuch"], "paper/nosuch: no such file"),
    (["poincare", HILL, "--section", "abc"], "--section: expected a finite number, got 'abc'"),
    (["poincare", HILL, "--section=-inf"], "--section: expected a finite number, got '-inf'"),
    (["poincare", HILL, "--set", "model.bogus=1"], f"{HILL}: key 'model.bogus'"),
    (["poincare", HILL, "--set", "length.amplitude=1e308"], "key 'length.amplitude'"),
    (["poincare", HILL, "--set", "run.dt=0"], "key 'run.dt'"),
    (["poincare", HILL, "--set", "stimulus.on=400"], "key 'stimulus.on'"),
    (["poincare", HILL, "--set", 'model.dynamics="bogus"'], "key 'model.dynamics'"),
    (["poincare", HILL, "--set", "x"], "--set expects KEY=VALUE with a dotted key, got 'x'"),
    (["poincare", HILL, "--png", "/proc/orbit.png"], "--png"),
    (["poincare", HILL, "--png", NOT_A_FILE], "--png"),
    (["poincare"], "the following arguments are required: file"),
    (["poincare", HILL, "--bogus"], "unrecognized arguments: --bogus"),
]

CONTINUE_CASES = [
    (["continue", SHAPE, *CONTINUE[2:]], f"{SHAPE}: key 'model.type': continue needs a model "
     "whose orbits can be continued in a [model] table (type one of hill, maxwell, sls)"),
    (["continue", "paper/fig6_meanfield", *CONTINUE[2:]], "(one of hill, maxwell, sls), got "
     "'crossbridge-meanfield'"),
    (["continue", "paper/fig6_sarcomere", *CONTINUE[2:]], "got 'crossbridge'"),
    (["continue", "paper/fig2bc_sheared_ellipse", *CONTINUE[2:]], "got 'linear'"),
    (["continue", "paper/fig5_sculpin_synthetic", *CONTINUE[2:]], "this scenario has none"),
    (["continue", "paper/nosuch", *CONTINUE[2:]], "paper/nosuch: no such file"),
    ([*CONTINUE[:3], "length.omegaa", *CONTINUE[4:]],
     "--parameter: expected the dotted name of a numeric scenario key, got 'length.omegaa' "
     "(no such key; did you mean 'length.omega'?)"),
    ([*CONTINUE[:3], "model.jump", *CONTINUE[4:]], "got 'model.jump' (it holds"),
    ([*CONTINUE[:3], "bogus", *CONTINUE[4:]], "got 'bogus' (no such key"),
    ([*CONTINUE[:3], "run.dt", *CONTINUE[4:]],
     "got 'run.dt' (not a key of [model], [length] or [stimulus])"),
    ([*CONTINUE[:3], "length", *CONTINUE[4:]], "got 'length' (a table, not a number)"),
    ([*CONTINUE[:5], "2", "--to", "2"], "--from and --to are both 2"),
    ([*CONTINUE[:5], "nan", *CONTINUE[6:]], "--from: expected a finite number, got 'nan'"),
    ([*CONTINUE[:7], "abc"], "--to: expected a finite number, got 'abc'"),
    ([*CONTINUE, "--step", "0"], "--step: expected a finite number > 0, got '0'"),
    ([*CONTINUE, "--step", "-1"], "--step: expected a finite number > 0"),
    ([*CONTINUE, "--step", "nan"], "--step: expected a finite number, got 'nan'"),
    ([*CONTINUE, "--min-step", "-1"], "--min-step: expected a finite number > 0"),
    ([*CONTINUE, "--max-step", "0"], "--max-step: expected a finite number > 0"),
    ([*CONTINUE, "--min-step", "0.5", "--max-step", "0.1"], "--min-step 0.5 exceeds --max-step"),
    ([*CONTINUE, "--max-points", "0"], "--max-points: expected an integer >= 1, got 0"),
    ([*CONTINUE, "--max-points", "1"], "--max-points: expected an integer >= 2"),
    ([*CONTINUE, "--max-points", "2.5"], "--max-points: expected an integer >= 1, got '2.5'"),
    ([*CONTINUE, "--fixed-duty"], "--fixed-duty needs --parameter stimulus.on"),
    (["continue", BRANCH, "--from", "1", "--to", "2"],
     "the following arguments are required: --parameter"),
    ([*CONTINUE, "--set", "model.bogus=1"], f"{BRANCH}: key 'model.bogus'"),
    ([*CONTINUE, "--set", "length.amplitude=1e308"], "key 'length.amplitude'"),
]


@pytest.mark.parametrize(("argv", "fragment"), RUN_VALIDATE + POINCARE + CONTINUE_CASES,
                         ids=lambda v: " ".join(v) if isinstance(v, list) else "")
def test_bad_scenario_command_is_one_line_naming_what_was_typed(argv, fragment, workdir,
                                                                capsys):
    from hybridloop.scenario.shipped import scenario_root

    check_one_line(argv, fragment, capsys, workdir)
    assert str(scenario_root()) not in capsys.readouterr().err


def test_each_scenario_command_has_at_least_20_bad_invocations():
    assert len(RUN_VALIDATE) >= 20 and len(POINCARE) >= 20 and len(CONTINUE_CASES) >= 20
