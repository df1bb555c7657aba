"""Every bad input gets one line on stderr, exit status 2 and nothing written.

The inputs: every file of the invalid corpus through ``hybridloop validate`` (and the
first ones through ``run``), bad options of every command, bad recordings through
``analyze``, odd output folders, a scenario or a recording that is a folder, a 5 MB line,
and ``HYBRIDLOOP_ARCH=bogus``. ``BAD_INPUT_COUNT`` below is the count the issue asks for.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.corpus import INVALID as CORPUS
from helpers.corpus import expected_fragment

from hybridloop.cli.main import cli

ROOT = Path(__file__).resolve().parents[1]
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
    (["bench", "switched", "--grid", "0"], "--grid: expected an integer >= 2"),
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


@pytest.mark.parametrize("path", CORPUS, ids=lambda p: p.name)
def test_every_corpus_file_is_one_line_from_validate(path, workdir, capsys):
    check_one_line(["validate", str(path)], expected_fragment(path), capsys, workdir)


@pytest.mark.parametrize("path", [p for p in CORPUS if p.name.startswith(("bytes-", "toml-",
                                                                          "resource-"))],
                         ids=lambda p: p.name)
def test_bad_files_are_one_line_from_run(path, workdir, capsys):
    check_one_line(["run", str(path)], expected_fragment(path), capsys, workdir)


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


# -- analyze and isometric (issue 21): options checked before anything is written ---------
TRIALS = ROOT / "tests" / "data" / "wl_duration_trials"
TWITCH = str(ROOT / "tests" / "data" / "twitch.ddf")
BAD_DDF = ROOT / "tests" / "data" / "bad"


def _recordings(folder: Path) -> dict[str, str]:
    """Small CSV files for the cases below, written before the snapshot of the folder."""
    import numpy as np

    t = np.arange(1, 2001) / 1000.0
    sine = np.sin(2 * np.pi * 5 * t)
    files = {"huge": (t, 1e300 * sine, 1e300 * (1 + sine), 0 * t),
             "moving": (t, sine, 1 + sine, (t % 0.2 < 0.01).astype(float)),
             "unstimulated": (t, 0 * t, 1 + np.exp(-t), 0 * t)}
    out = {}
    for name, columns in files.items():
        path = folder / f"{name}.csv"
        np.savetxt(path, np.column_stack(columns), delimiter=",", comments="",
                   header="time,length,force,stimulus")
        out[name] = str(path)
    (folder / "times_bad.csv").write_text("name,when\nworkloop.ddf,1\n")
    (folder / "times_missing.csv").write_text("File_ID,mtime\nother.ddf,1\n")
    (folder / "times_text.csv").write_text("File_ID,mtime\nworkloop.ddf,abc\n")
    (folder / "times_nan.csv").write_text("File_ID,mtime\nworkloop.ddf,nan\n")
    (folder / "times_equal.csv").write_text("File_ID,mtime\n01_4pulse.ddf,5\n02_2pulse.ddf,5\n")
    (folder / "a_file").write_text("not a folder\n")
    return out


def _analyze_cases(folder: Path) -> list[tuple[list[str], str]]:
    csv = _recordings(folder)
    a = "analyze"
    two = [str(TRIALS / "01_4pulse.ddf"), str(TRIALS / "02_2pulse.ddf")]
    return [
        ([a, WORKLOOP, "--run-times", "nosuch.csv"], "--run-times nosuch.csv: cannot read"),
        ([a, WORKLOOP, "--run-times", "times_bad.csv"],
         "--run-times times_bad.csv: cannot read run times (expected a CSV with columns"),
        ([a, WORKLOOP, "--run-times", "times_missing.csv"],
         "--run-times times_missing.csv: no time for workloop.ddf"),
        ([a, WORKLOOP, "--run-times", "times_text.csv"], "'abc'"),
        ([a, WORKLOOP, "--run-times", "times_nan.csv"],
         "--run-times times_nan.csv: the time of workloop.ddf is not finite"),
        ([a, *two, "--time-correct"], "--time-correct needs run times: --run-times FILE"),
        ([a, WORKLOOP, "--run-times", "mtime", "--time-correct"],
         "--time-correct needs at least two trials, got 1"),
        ([a, *two, "--run-times", "times_equal.csv", "--time-correct"],
         "--time-correct: the run times (--run-times times_equal.csv) span no time"),
        ([a, *two, "--sort-by", "time"], "--sort-by time needs run times"),
        ([a, WORKLOOP, "--keep", "0"], "--keep: expected 1 <= first <= last, got '0'"),
        ([a, WORKLOOP, "--keep", "a"], "--keep: expected cycle numbers and ranges such as"),
        ([a, WORKLOOP, "--keep", "3:2"], "--keep: expected 1 <= first <= last, got '3:2'"),
        ([a, WORKLOOP, "--keep", "2,5:4"], "got '5:4' of '2,5:4'"),
        ([a, WORKLOOP, "--keep", "9"], "cycle(s) 9 requested but the recording has 6"),
        ([a, WORKLOOP, "--whole-tolerance", "-1"], "--whole-tolerance: expected a finite "
         "number >= 0, got '-1'"),
        ([a, WORKLOOP, "--whole-tolerance", "nan"], "--whole-tolerance: expected a finite"),
        ([a, WORKLOOP, "--length-unit", "furlong"], "--length-unit: expected one of"),
        ([a, WORKLOOP, "--force-unit", "kgf"], "--force-unit: expected one of"),
        ([a, WORKLOOP, "--time-unit", "h"], "--time-unit: invalid choice: 'h'"),
        ([a, WORKLOOP, "--cycles", "x"], "--cycles: invalid choice: 'x'"),
        ([a, WORKLOOP, "--power", "watts"], "--power: invalid choice: 'watts'"),
        ([a, WORKLOOP, "--format", "xls"], "--format: invalid choice: 'xls'"),
        ([a, str(TRIALS), "--pattern", " "], "--pattern: expected a shell pattern"),
        ([a, WORKLOOP, "--out", "a_file"], "--out a_file: a_file is a file, not a folder"),
        ([a, WORKLOOP, "--tables", "--no-figures", "--out", "a_file/t"],
         "--out a_file/t: a_file is a file, not a folder"),
        ([a, csv["huge"]], "huge.csv: length sample 1 is"),
        ([a, csv["huge"], "--keep", "2"], "the work and power of a cycle overflow"),
        ([a, "absent.ddf"], "absent.ddf: cannot read file"),
        ([a, csv["moving"], "--format", "ddf"], "moving.csv"),
        ([a, str(BAD_DDF / "invalid_exp.ddf")], "invalid_exp.ddf:17: unknown stimulus action"),
        (["bench", a, "--repeat", "0"], "--repeat: expected an integer >= 1, got 0"),
        (["bench", a, "--short", "10"], "--short and --long: expected 1000 <= short < long"),
        (["bench", a, "--short", "5000", "--long", "4000"], "got 5000 and 4000"),
        (["bench", a, "--long", "1000000000"], "<= 50,000,000 samples, got 200000 and "
         "1000000000"),
        (["bench", a, "--long", "2e6"], "--long: invalid int value: '2e6'"),
    ]


def _isometric_cases(folder: Path) -> list[tuple[list[str], str]]:
    csv = _recordings(folder)
    i = "isometric"
    return [
        ([i, WORKLOOP], "workloop.ddf: the length moves (range 6.33 mm, a work-loop protocol"),
        ([i, csv["moving"]], "moving.csv: the length moves (range 1.999 mm, more than 0.1 mm)"),
        ([i, TWITCH, WORKLOOP], "workloop.ddf: the length moves"),
        ([i, csv["unstimulated"]], "unstimulated.csv: the stimulus channel is never on"),
        ([i, csv["huge"]], "huge.csv: length sample 1 is"),
        ([i, TWITCH, "--rise", "0,90"], "--rise: percentages must lie strictly between 0 "
         "and 100, got 0"),
        ([i, TWITCH, "--rise", "10,100"], "--rise: percentages must lie strictly between"),
        ([i, TWITCH, "--rise", "abc"], "--rise: expected comma-separated percentages such as "
         "10,90, got 'abc'"),
        ([i, TWITCH, "--rise", "10,,90"], "got '10,,90'"),
        ([i, TWITCH, "--rise", "nan"], "--rise: percentages must lie strictly between 0 and "
         "100, got nan"),
        ([i, TWITCH, "--relax", "150"], "--relax: percentages must lie strictly between"),
        ([i, TWITCH, "--relax", "x"], "--relax: expected comma-separated percentages"),
        ([i, TWITCH, "--relax=-5"], "--relax: percentages must lie strictly between 0 and "
         "100, got -5"),
        ([i, TWITCH, "--gear-ratio", "0"], "--gear-ratio: expected a finite number > 0"),
        ([i, TWITCH, "--gear-ratio", "nan"], "--gear-ratio: expected a finite number"),
        ([i, TWITCH, "--kind", "workloop"], "--kind: invalid choice: 'workloop'"),
        ([i, TWITCH, "--time-unit", "h"], "--time-unit: invalid choice: 'h'"),
        ([i, TWITCH, "--force-unit", "kgf"], "--force-unit: expected one of"),
        ([i, "absent.csv"], "absent.csv: cannot read CSV recording"),
        ([i, str(folder)], "is a folder; expected a CSV recording"),
        ([i, str(BAD / "nan.csv")], "nan.csv:4: column 'length': nan is not a finite sample"),
        ([i, str(BAD / "bom.csv")], "bom.csv:1: starts with a UTF-8 byte-order mark"),
        ([i, str(BAD_DDF / "invalid_exp.ddf")], "invalid_exp.ddf:17: unknown stimulus"),
        ([i, TWITCH, "--rise", "50,-1"], "--rise: percentages must lie strictly between 0 "
         "and 100, got -1"),
    ]


def test_bad_analyze_invocations_are_one_line_and_write_nothing(workdir, capsys):
    cases = _analyze_cases(workdir)
    assert len(cases) >= 20
    for argv, fragment in cases:
        check_one_line(argv, fragment, capsys, workdir)
    assert not (workdir / "runs").exists()


def test_bad_isometric_invocations_are_one_line(workdir, capsys):
    cases = _isometric_cases(workdir)
    assert len(cases) >= 20
    for argv, fragment in cases:
        check_one_line(argv, fragment, capsys, workdir)
# --- sweep and bench: options, --over syntax, cluster options, a file without [sweep] -------
SWEEP = "examples/crossbridge_phase_duration"

SWEEP_CASES = [
    # errors in a shipped scenario name what was typed, not the installed file's path
    (["sweep", SWEEP, "--set", "model.bogus=1", "--dry-run"],
     f"hybridloop: {SWEEP}: key 'model.bogus': unknown key"),
    (["sweep", SWEEP, "--set", "length.omega=-1"],
     f"hybridloop: {SWEEP}: key 'length.omega': expected a finite number > 0"),
    (["sweep", SWEEP, "--workers", "0"], "--workers: expected an integer >= 1, got 0"),
    (["sweep", SWEEP, "--workers", "-2"], "--workers: expected an integer >= 1, got -2"),
    (["sweep", SWEEP, "--workers", "two"], "--workers: expected an integer >= 1, got 'two'"),
    (["sweep", SWEEP, "--threads", "0"], "--threads: expected an integer >= 1, got 0"),
    (["sweep", SWEEP, "--threads", "1.5"], "--threads: expected an integer >= 1, got '1.5'"),
    (["sweep", SWEEP, "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"],
     "--workers sizes a local cluster; with --scheduler"),
    (["sweep", SWEEP, "--scheduler", "no_such_file.json"],
     "--scheduler no_such_file.json: cannot connect (no such scheduler file"),
    (["sweep", SWEEP, "--over", "stimulus.on"], "got 'stimulus.on'"),
    (["sweep", SWEEP, "--over", "=1,2"], "got '=1,2'"),
    (["sweep", SWEEP, "--over", "stimulus.on="], "got 'stimulus.on='"),
    (["sweep", SWEEP, "--over", "stimulus.on=0:90"], "--over 'stimulus.on=0:90': expected"),
    (["sweep", SWEEP, "--over", "stimulus.on=0:90:0"], "--over 'stimulus.on=0:90:0'"),
    (["sweep", SWEEP, "--over", "stimulus.on=0:90:-3"], "--over 'stimulus.on=0:90:-3'"),
    (["sweep", SWEEP, "--over", "stimulus.on=0:90:2.5"], "--over 'stimulus.on=0:90:2.5'"),
    (["sweep", SWEEP, "--over", "stimulus.on=a:b:3"], "--over 'stimulus.on=a:b:3'"),
    (["sweep", SWEEP, "--over", "stimulus.on=0:nan:3"], "--over 'stimulus.on=0:nan:3'"),
    (["sweep", SWEEP, "--over", "stimulus.on=0:90:3:4"], "--over 'stimulus.on=0:90:3:4'"),
    (["sweep", SWEEP, "--over", "stimulus.on=x,y"], "--over 'stimulus.on=x,y': 'x' is not"),
    (["sweep", SWEEP, "--over", "stimulus.bogus=1,2"], "key 'stimulus.bogus': sweep point 0"),
    (["sweep", SWEEP, "--over", "nosection.key=1,2"], "key 'nosection'"),
    (["sweep", SWEEP, "--over", "stimulus.on=-400,10"], "stimulus.on = -400"),
    (["sweep", SWEEP, "--over", "model.n=0,10"], "model.n = 0"),
    (["sweep", SWEEP, "--over", "stimulus.on=0:90:100000"], "the grid has 600,000 points"),
    (["sweep", SWEEP, "--set", "model.n"], "--set expects KEY=VALUE"),
    (["sweep", SWEEP, "--set", "model.bogus=1"], "key 'model.bogus': unknown key"),
    (["sweep", SWEEP, "--set", "model.n=-5"], "key 'model.n': expected an integer >= 1"),
    (["sweep", FAST], "a sweep needs at least one axis"),
    (["sweep", FAST, "--dry-run"], "a sweep needs at least one axis"),
    (["sweep", "no/such/scenario"], "no/such/scenario: no such file"),
    (["sweep", SWEEP, "--resume", "--out", "nothing_here"], "--resume: nothing_here holds no"),
    (["sweep", SWEEP, "--resume"], "--resume: runs/crossbridge_phase_duration holds no sweep"),
    (["sweep", SWEEP, "--out", "/proc/x"], "kernel file system"),
    (["sweep", SWEEP, "--bogus"], "unrecognized arguments: --bogus"),
    (["sweep"], "the following arguments are required: file"),
]

BENCH_CASES = [
    (["bench", "crossbridge", "--n", "10"], "--n: expected an integer >= 24, got 10"),
    (["bench", "crossbridge", "--n", "1e6"], "--n: expected an integer >= 24, got '1e6'"),
    (["bench", "crossbridge", "--steps", "0"], "--steps: expected an integer >= 1, got 0"),
    (["bench", "crossbridge", "--numpy-steps", "-1"], "--numpy-steps: expected an integer"),
    (["bench", "crossbridge", "--repeat", "0"], "--repeat: expected an integer >= 1, got 0"),
    (["bench", "crossbridge", "--dt", "0"], "--dt: expected a finite number > 0, got '0'"),
    (["bench", "crossbridge", "--dt", "inf"], "--dt: expected a finite number, got 'inf'"),
    (["bench", "switched", "--grid", "1"], "--grid: expected an integer >= 2, got 1"),
    (["bench", "switched", "--rtol=-1e-8"], "--rtol: expected a finite number > 0"),
    (["bench", "switched", "--scipy-points", "-3"], "--scipy-points: expected an integer >= 0"),
    (["bench", "switched", "--threads", "x"], "--threads: expected an integer >= 1, got 'x'"),
    (["bench", "switched", "--arch", "tpu"], "--arch: invalid choice: 'tpu'"),
    (["bench", "continuation", "--points", "1"], "--points: expected an integer >= 2, got 1"),
    (["bench", "continuation", "--brute-points", "-1"], "--brute-points: expected an integer"),
    (["bench", "continuation", "--tol", "0"], "--tol: expected a finite number > 0, got '0'"),
    (["bench", "continuation", "--tol", "nan"], "--tol: expected a finite number, got 'nan'"),
    (["bench", "sweep", "--points", "1"], "--points: expected an integer >= 2, got 1"),
    (["bench", "sweep", "--n", "23"], "--n: expected an integer >= 24, got 23"),
    (["bench", "sweep", "--cycles", "0"], "--cycles: expected an integer >= 1, got 0"),
    (["bench", "sweep", "--repeat", "two"], "--repeat: expected an integer >= 1, got 'two'"),
    (["bench", "meanfield", "--grid", "1"], "--grid: expected an integer >= 2, got 1"),
    (["bench", "meanfield", "--period", "-40"], "--period: expected a finite number > 0"),
    (["bench", "meanfield", "--mc-n", "5"], "--mc-n: expected an integer >= 24, got 5"),
    (["bench", "meanfield", "--mc-cycles", "0"], "--mc-cycles: expected an integer >= 1"),
    (["bench", "meanfield", "--repeat", "-1"], "--repeat: expected an integer >= 1, got -1"),
    (["bench", "analyze", "--short", "10"], "--short and --long: expected 1000 <= short"),
    (["bench", "analyze", "--short", "5000", "--long", "4000"], "got 5000 and 4000"),
    (["bench", "nosuch"], "invalid choice: 'nosuch'"),
    (["bench"], "the following arguments are required: target"),
]


@pytest.mark.parametrize(("argv", "fragment"), SWEEP_CASES + BENCH_CASES,
                         ids=lambda v: " ".join(v) if isinstance(v, list) else "")
def test_bad_sweep_and_bench_invocations_are_one_line(argv, fragment, workdir, capsys):
    check_one_line(argv, fragment, capsys, workdir)


def test_sweep_out_that_is_a_file_is_one_line(workdir, capsys):
    (workdir / "a_file").write_text("not a folder\n")
    for out, fragment in (("a_file", "a_file: is a file, not a sweep folder"),
                          ("a_file/deeper", "a_file is a file, not a folder")):
        check_one_line(["sweep", SWEEP, "--out", out], fragment, capsys, workdir)


def test_an_unreachable_cluster_leaves_no_sweep_folder(workdir, capsys, monkeypatch):
    """The folder is reserved before the cluster starts; a cluster that fails removes it."""
    from hybridloop.core.errors import HybridloopError
    from hybridloop.sweep import engine

    def refuse(*args, **kwargs):
        raise HybridloopError("--scheduler tcp://127.0.0.1:1: cannot connect (refused)")

    monkeypatch.setattr(engine, "_run_points", refuse)
    check_one_line(["sweep", SWEEP, "--scheduler", "tcp://127.0.0.1:1", "--quiet"],
                   "cannot connect (refused)", capsys, workdir)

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
    (["poincare", HILL, "--png", "/proc/orbit.png"], "--png /proc: cannot write in the folder"),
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
