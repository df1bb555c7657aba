"""A real Dask cluster for tests: `dask scheduler` and two `dask worker` processes on
localhost (what a user starts by hand, docs/sweeps.md), stopped when the block ends."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path


class dask_cluster:
    """`dask scheduler` and two `dask worker` processes on localhost, stopped at exit."""

    def __init__(self, tmp_path: Path):
        self.file = tmp_path / "scheduler.json"
        self.procs: list[subprocess.Popen] = []

    def __enter__(self) -> Path:
        dask = str(Path(sys.executable).with_name("dask"))
        self.procs.append(subprocess.Popen(
            [dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(self.file)], stderr=subprocess.DEVNULL))
        deadline = time.time() + 60
        while not self.file.exists() and time.time() < deadline:
            time.sleep(0.2)
        for _ in range(2):
            self.procs.append(subprocess.Popen(
                [dask, "worker", "--scheduler-file", str(self.file), "--nthreads", "1",
                 "--host", "127.0.0.1", "--no-dashboard"], stderr=subprocess.DEVNULL))
        from distributed import Client

        with Client(scheduler_file=str(self.file)) as client:
            client.wait_for_workers(2, timeout=60)
        return self.file

    def __exit__(self, *exc) -> None:
        for proc in reversed(self.procs):
            proc.terminate()
        for proc in self.procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
