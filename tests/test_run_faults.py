"""Faults around a run, through the real command line in subprocesses: parallel runs into
one folder, SIGINT/SIGTERM/SIGHUP at several moments, kill -9 and its stale temporary,
--overwrite of a folder that is not a run folder, permissions, --quiet and closed pipes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

FAST = "examples/tunable_material_loops"
# A run of a few seconds (Taichi import, compile, 3 × 7000 steps of 20,000 motors).
SLOW = ["examples/crossbridge_basis", "--set", "model.n=20000", "--threads", "1"]


def hybridloop(*args: str, cwd: Path, **kw) -> subprocess.Popen:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    env.pop("HYBRIDLOOP_ARCH", None)
    return subprocess.Popen([sys.executable, "-m", "hybridloop", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def finish(proc: subprocess.Popen, timeout: float = 240) -> tuple[int, str, str]:
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err


def leftovers(runs: Path) -> list[str]:
    return sorted(p.name for p in runs.iterdir() if p.name.startswith(".")) if runs.exists() \
        else []


@pytest.mark.slow
def test_parallel_runs_into_one_default_folder_keep_every_result(tmp_path):
    procs = [hybridloop("run", FAST, "--quiet", "--set", f"seed={k}", cwd=tmp_path)
             for k in range(4)]
    results = [finish(p) for p in procs]
    assert [rc for rc, _, _ in results] == [0] * 4, [err for _, _, err in results]
    folders = [out.strip().splitlines()[-1] for _, out, _ in results]
    assert len(set(folders)) == 4, folders
    seeds = sorted(json.loads((tmp_path / f / "summary.json").read_text())["seed"]
                   for f in folders)
    assert seeds == [0, 1, 2, 3]  # four complete folders, one per run
    assert leftovers(tmp_path / "runs") == []


def test_parallel_runs_into_one_explicit_out_never_replace(tmp_path):
    procs = [hybridloop("run", FAST, "--quiet", "--out", "mine", "--set", f"seed={k}",
                        cwd=tmp_path) for k in range(3)]
    results = [finish(p) for p in procs]
    codes = sorted(rc for rc, _, _ in results)
    assert codes == [0, 2, 2], [err for _, _, err in results]
    for rc, _, err in results:
        if rc == 2:
            assert "the output folder exists" in err and len(err.strip().splitlines()) == 1
    winner = next(out for rc, out, _ in results if rc == 0).strip()
    assert winner == "mine" and (tmp_path / "mine" / "summary.json").is_file()


def test_overwrite_replaces_only_a_run_folder(tmp_path):
    thesis = tmp_path / "thesis"
    thesis.mkdir()
    (thesis / "chapter1.tex").write_text("years of work\n")
    rc, _, err = finish(hybridloop("run", FAST, "--out", "thesis", "--overwrite", cwd=tmp_path))
    assert rc == 2 and "only replaces a hybridloop run folder" in err
    assert (thesis / "chapter1.tex").read_text() == "years of work\n"
    assert finish(hybridloop("run", FAST, "--out", "r", "--quiet", cwd=tmp_path))[0] == 0
    rc, out, _ = finish(hybridloop("run", FAST, "--out", "r", "--overwrite", "--quiet",
                                   "--set", "seed=7", cwd=tmp_path))
    assert rc == 0 and out.strip() == "r"
    assert json.loads((tmp_path / "r" / "summary.json").read_text())["seed"] == 7
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize(("sig", "delay"), [(signal.SIGTERM, 0.8), (signal.SIGTERM, 2.5),
                                            (signal.SIGINT, 1.5), (signal.SIGHUP, 3.5)],
                         ids=["TERM-at-start", "TERM-mid-run", "INT-early", "HUP-late"])
def test_signal_leaves_nothing_half_written(tmp_path, sig, delay):
    proc = hybridloop("run", *SLOW, cwd=tmp_path)
    time.sleep(delay)
    proc.send_signal(sig)
    rc, out, err = finish(proc)
    runs = tmp_path / "runs"
    assert leftovers(runs) == [], "no temporary may be left"
    if rc == 0:  # it finished before the signal arrived: then the folder is whole
        assert (runs / "crossbridge_basis" / "summary.json").is_file()
        return
    if rc == -sig:  # it came during interpreter start-up, before hybridloop ran at all
        assert not runs.exists()
        return
    assert rc == 128 + sig, err
    assert err.strip().splitlines()[-1] == (f"hybridloop: interrupted by {sig.name}; no run "
                                            "folder was written")
    assert "Traceback" not in err
    assert not runs.exists() or list(runs.iterdir()) == []


def test_kill_9_leaves_a_temporary_that_the_next_run_removes(tmp_path):
    proc = hybridloop("run", *SLOW, cwd=tmp_path)
    runs = tmp_path / "runs"
    deadline = time.monotonic() + 60
    while not leftovers(runs) and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.kill()
    finish(proc)
    stale = leftovers(runs)
    assert len(stale) == 1 and f".{proc.pid}." in stale[0], stale  # the pid is in the name
    rc, out, err = finish(hybridloop("run", FAST, "--quiet", cwd=tmp_path))
    assert rc == 0
    assert f"removed runs/{stale[0]}" in err and f"process {proc.pid}" in err
    assert leftovers(runs) == []
    assert not (runs / "crossbridge_basis").exists(), "its empty placeholder goes too"


def test_run_folder_has_the_users_permissions_and_quiet_prints_only_the_path(tmp_path):
    proc = hybridloop("run", "examples/crossbridge_basis", "--set", "model.n=2000",
                      "--set", "run.replicas=1", "--quiet", cwd=tmp_path,
                      preexec_fn=lambda: os.umask(0o027))
    rc, out, err = finish(proc)
    assert rc == 0, err
    assert out == "runs/crossbridge_basis\n", "the path is the only (last) stdout line"
    assert err == "", "--quiet: not even the Taichi banner"
    folder = tmp_path / "runs" / "crossbridge_basis"
    assert folder.stat().st_mode & 0o777 == 0o750  # 0777 less the umask, not mkdtemp's 0700
    assert (folder / "summary.json").stat().st_mode & 0o777 == 0o640


def test_closed_pipe_ends_quietly(tmp_path):
    for command in ("list", "schema"):
        proc = subprocess.run(f"{sys.executable} -m hybridloop {command} | head -1",
                              shell=True, cwd=tmp_path, capture_output=True, text=True,
                              executable="/bin/bash")
        assert proc.returncode == 0 and len(proc.stdout.splitlines()) == 1
        assert proc.stderr == "", proc.stderr
        status = subprocess.run(f"set -o pipefail; {sys.executable} -m hybridloop {command} "
                                "| head -c1 >/dev/null", shell=True, cwd=tmp_path,
                                executable="/bin/bash").returncode
        assert status in (0, 141)  # 141 = 128 + SIGPIPE when the pipe closed mid-output


def test_a_signal_hidden_behind_another_exception_still_exits_as_the_signal(capsys):
    """Taichi's import turns the interrupt a SIGHUP raises into an ``ImportError``
    ("initialization failed"); the CLI must still exit 128 + 1 with its one line, not a
    traceback. Simulated in-process: the handler's ``Terminated`` is caught and replaced."""
    from hybridloop.system import signals
    from hybridloop.system.unix import guarded

    def main_hiding_the_signal() -> int:
        try:
            os.kill(os.getpid(), signal.SIGHUP)
            time.sleep(1.0)  # the handler runs at the next bytecode; never reached
        except KeyboardInterrupt as exc:
            raise ImportError("initialization failed") from exc
        return 0

    previous = {name: signal.getsignal(getattr(signal, name)) for name in signals.HANDLED}
    signals.install()
    try:
        status = guarded(main_hiding_the_signal)
    finally:
        for name, handler in previous.items():
            signal.signal(getattr(signal, name), handler)
        signals._state["raised"] = None
    assert status == 128 + signal.SIGHUP
    assert "interrupted by SIGHUP" in capsys.readouterr().err

    def main_failing() -> int:  # without a signal, another exception is not swallowed
        raise ImportError("a real import error")

    with pytest.raises(ImportError, match="a real import error"):
        guarded(main_failing)
