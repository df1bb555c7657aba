"""Process start-up: what ``import hybridloop`` sets up before Taichi is imported."""

from __future__ import annotations

import subprocess
import sys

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
    assert all(sys.modules[name].__spec__.origin == "frozen" for name in frozen.values()
               if name in sys.modules)
