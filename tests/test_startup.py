"""Process start-up and exit: what ``import hybridloop`` sets up before Taichi is imported, and
what a command leaves behind when it ends quickly."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from helpers.scenario_text import PROTOCOL

TINY = """
name = "tiny"
description = "test: a small crossbridge work loop"
[model]
type = "crossbridge"
n = 200
""" + PROTOCOL + """
[run]
cycles = 1
"""

# A fresh interpreter, so the import order is the CLI's and a Dask worker's.
PROBE = """
import inspect, sys
import hybridloop
import importlib._bootstrap as bootstrap
code = bootstrap._call_with_frames_removed.__code__  # no __module__: the file decides
module = inspect.getmodule(code, code.co_filename)
print(code.co_filename, module is bootstrap, 'taichi' in sys.modules, sep='|')
"""


def test_import_system_frames_resolve_without_walking_sys_modules():
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                         check=True).stdout.strip().split("|")
    assert out == ["<frozen importlib._bootstrap>", "True", "False"]


def test_the_mapping_is_added_once_and_names_loaded_frozen_modules():
    import inspect

    from hybridloop.system.frozen import map_frozen_modules

    map_frozen_modules()  # frozen modules imported since hybridloop was
    assert map_frozen_modules() == 0, "each is added once"
    frozen = {k: v for k, v in inspect.modulesbyfile.items() if k.startswith("<frozen ")}
    assert frozen["<frozen importlib._bootstrap_external>"] == "importlib._bootstrap_external"


@pytest.mark.slow
def test_a_command_leaves_its_compiled_kernels_in_taichis_cache(tmp_path: Path):
    """The console script's quick exit (``system.shutdown``) must not skip the offline
    cache, which Taichi writes only when its program is destroyed."""
    scenario = tmp_path / "tiny.toml"
    scenario.write_text(TINY)
    cache = tmp_path / "ticache"
    env = {**os.environ, "TI_OFFLINE_CACHE_FILE_PATH": str(cache)}
    subprocess.run([sys.executable, "-m", "hybridloop", "run", str(scenario), "--out",
                    str(tmp_path / "run"), "--quiet", "--threads", "1"], env=env, check=True,
                   capture_output=True)
    assert (tmp_path / "run" / "summary.json").is_file()
    assert len([p for p in cache.rglob("*") if p.is_file()]) >= 2, "kernels and their index"
