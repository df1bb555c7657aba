"""The layout's rules, checked on the source with ``ast`` (see ARCHITECTURE.md).

Layers, lowest first; a module may import from its own layer's package and from strictly
lower layers, never upwards and never sideways between two packages of one rank:

    core → system, loops, switched → models, data → fitting → figures → scenario → workflows
    → sweep → cli

``hybridloop.kernels`` (the top-level ``kernels/`` folder) imports nothing from the package
(constants travel in the kernels' frozen configs), so any layer may use it. The package's
``__init__`` (re-exports), ``__main__`` and ``_version`` stand outside the layers. Every
import counts, also those inside functions, and the module graph has no cycle.

The tests are specifications that stand alone: no test module imports another (or
``conftest``); what several share lives in ``tests/helpers/`` or is a fixture.

Sizes are no rule: a module holds one concept and is as long as the concept needs.
``python tests/tools/architecture.py sizes`` reports the longest modules and functions for
review.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
RANK = {"core": 0, "system": 1, "loops": 1, "switched": 1, "models": 2, "data": 2, "fitting": 3,
        "figures": 4, "scenario": 5, "workflows": 6, "sweep": 7, "cli": 8}
OUTSIDE = {"hybridloop", "hybridloop.__main__", "hybridloop._version"}


def _modules() -> dict[str, Path]:
    found = {}
    for path in sorted((ROOT / "hybridloop").rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        found[name] = path
    for path in sorted((ROOT / "kernels").glob("*.py")):
        stem = path.stem
        found["hybridloop.kernels" + ("" if stem == "__init__" else f".{stem}")] = path
    return found


MODULES = _modules()


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _imports(name: str) -> set[str]:
    """Every hybridloop module ``name`` imports (relative imports resolved)."""
    tree = ast.parse(MODULES[name].read_text())
    package = name if _is_package(name) else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("hybridloop")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if not target.startswith("hybridloop"):
                continue
            for alias in node.names:  # `from pkg import module` names a module
                sub = f"{target}.{alias.name}"
                out.add(sub if sub in MODULES else target)
    return {m for m in out if m in MODULES and m != name}


def _layer(name: str) -> str | None:
    parts = name.split(".")
    if name in OUTSIDE or len(parts) < 2:
        return None
    return parts[1]


def test_every_subpackage_has_a_rank():
    layers = {_layer(m) for m in MODULES} - {None, "kernels"}
    assert layers == set(RANK)


@pytest.mark.parametrize("name", sorted(m for m in MODULES if _layer(m) == "kernels"))
def test_kernels_import_nothing_from_the_package(name):
    """Kernel modules may build on each other (a Lawson batch extends the RK4 one), on
    nothing else of the package."""
    assert {m for m in _imports(name) if not m.startswith("hybridloop.kernels")} == set()


@pytest.mark.parametrize("name", sorted(m for m in MODULES if _layer(m) in RANK))
def test_imports_run_one_way(name):
    mine = _layer(name)
    bad = []
    for target in _imports(name):
        theirs = _layer(target)
        if theirs in (None, "kernels", mine) and target not in ("hybridloop",):
            if theirs is None and target != "hybridloop._version":
                bad.append(target)
            continue
        if theirs is None or RANK[theirs] >= RANK[mine]:
            bad.append(target)
    assert not bad, f"{name} ({mine}, rank {RANK[mine]}) imports against the direction: {bad}"


def test_no_import_cycles():
    graph = {m: _imports(m) - {"hybridloop"} for m in MODULES if m not in OUTSIDE}
    state: dict[str, int] = {}

    def visit(node: str, path: list[str]) -> list[str] | None:
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path + [node, nxt]
            if nxt not in state and (cycle := visit(nxt, path + [node])):
                return cycle
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state:
            cycle = visit(start, [])
            assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_the_rule_catches_an_upward_import(tmp_path):
    """The checker itself: a core module importing a workflow is reported."""
    fake = "hybridloop.core.fake"
    MODULES[fake] = tmp_path / "fake.py"
    MODULES[fake].write_text("from ..workflows import runner\n")
    try:
        with pytest.raises(AssertionError, match="against the direction"):
            test_imports_run_one_way(fake)
    finally:
        del MODULES[fake]


def test_every_subpackage_is_installed():
    """pyproject lists packages by hand (kernels/ and scenarios/ are mapped): none forgotten."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "packages"])
    folders = {".".join(p.parent.relative_to(ROOT).parts)
               for p in (ROOT / "hybridloop").rglob("__init__.py")}
    assert folders <= listed, folders - listed


def _resolved_by_name(name: str) -> set[str]:
    """Modules named by a literal ``resolve("hybridloop.x.y:attr")`` call in ``name``: an
    import the ast rule above cannot see."""
    out = set()
    for node in ast.walk(ast.parse(MODULES[name].read_text())):
        if not isinstance(node, ast.Call) or not node.args:
            continue
        func = node.func
        called = func.id if isinstance(func, ast.Name) else getattr(func, "attr", "")
        first = node.args[0]
        if called == "resolve" and isinstance(first, ast.Constant) and isinstance(
                first.value, str) and first.value.startswith("hybridloop."):
            out.add(first.value.partition(":")[0])
    return out


@pytest.mark.parametrize("name", sorted(m for m in MODULES if _layer(m) in RANK))
def test_imports_by_name_run_one_way_too(name):
    """``resolve`` with a literal path is an import: it obeys the same direction (the
    catalogue's factories are data, resolved by the runner above them, and not counted)."""
    mine = _layer(name)
    bad = [t for t in _resolved_by_name(name)
           if _layer(t) in RANK and RANK[_layer(t)] > RANK[mine]]
    assert not bad, f"{name} ({mine}) resolves a module above it by name: {bad}"


def test_the_layer_table_of_architecture_md_gives_these_ranks():
    """The page's "| rank | subpackage |" table states the rule this file enforces."""
    rows = re.findall(r"^\|\s*(\d+)\s*\|\s*`(\w+)/`", (ROOT / "ARCHITECTURE.md").read_text(),
                      re.M)
    assert {folder: int(rank) for rank, folder in rows} == RANK


TESTS = ROOT / "tests"


def _test_tree() -> dict[str, Path]:
    """Importable names of the tests' own modules: ``test_x``, ``conftest``, ``helpers.y``,
    ``tools.z`` (pytest puts ``tests/`` on ``sys.path``)."""
    out = {}
    for path in TESTS.rglob("*.py"):
        parts = path.relative_to(TESTS).with_suffix("").parts
        if parts[0] in ("data", "scenarios"):  # fixtures and their generating scripts
            continue
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def _shared_test_code(source: str, package: str, local: set[str]) -> list[str]:
    """Test modules and conftests that ``source`` (a module of ``package``, "" for the top of
    ``tests/``) imports; ``local`` is every importable name of the tests' own modules."""
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")[: len(package.split(".")) - node.level + 1] \
                if node.level else []
            target = ".".join([*filter(None, base), *([node.module] if node.module else [])])
            found.add(target)
            found |= {".".join(filter(None, [target, a.name])) for a in node.names} & local
    return sorted(n for n in found if n.split(".")[0] in local and any(
        part.startswith("test_") or part == "conftest" for part in n.split(".")))


@pytest.mark.parametrize("name", sorted(_test_tree()))
def test_no_test_module_imports_another(name):
    tree = _test_tree()
    path = tree[name]
    package = ".".join(path.relative_to(TESTS).parts[:-1])
    bad = _shared_test_code(path.read_text(), package, set(tree))
    assert not bad, f"tests/{path.relative_to(TESTS)} imports {bad}: move what they share " \
                    "into tests/helpers/ (or a conftest fixture)"


def test_the_rule_catches_a_test_importing_another():
    """The checker itself, on plain, ``from``, function-level and relative imports."""
    local = {"test_a", "test_a.sub", "conftest", "helpers", "helpers.corpus"}
    cases = {"from test_a import X\n": ("", ["test_a"]),
             "import conftest\n": ("", ["conftest"]),
             "def f():\n    import test_a.sub\n": ("", ["test_a.sub"]),
             "from .. import test_a\n": ("helpers", ["test_a"]),
             "from helpers import corpus\n": ("", []),
             "from . import corpus\n": ("helpers", []),
             "import numpy\nfrom hybridloop import cli\n": ("", [])}
    for source, (package, expected) in cases.items():
        assert _shared_test_code(source, package, local) == expected, source
