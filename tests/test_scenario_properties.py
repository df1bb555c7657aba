"""Property tests: random mutations of every shipped scenario load or raise ScenarioError.

Mutations: a value of any TOML kind put at any key (existing or new, at any depth), a key
or table deleted, a table added, and byte-level corruption of the file (flips, inserts,
deletions, truncation). Never another exception. A subset goes through the command line
in subprocesses: exit 0 or 2, never a traceback.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hybridloop import ScenarioError, load_scenario
from hybridloop.scenario.load import dump_toml, tomllib

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "scenarios").rglob("*.toml"))
RAW = {p: tomllib.loads(p.read_text()) for p in SHIPPED}

scalars = st.one_of(
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from([0, 1, -1, 0.0, 1e308, -1e308, 1e-300, 2**31, 2**63, 10**12]),
    st.text(max_size=12), st.sampled_from(["auto", "", "sine", "pulse-train", "../x", "cpu"]),
    st.booleans())
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(min_size=1, max_size=6), inner,
                                                 max_size=3)), max_leaves=6)


def _paths(table: dict, prefix=()) -> list[tuple[str, ...]]:
    out = []
    for key, value in table.items():
        out.append((*prefix, key))
        if isinstance(value, dict):
            out += _paths(value, (*prefix, key))
    return out


@st.composite
def mutated(draw):
    path = draw(st.sampled_from(SHIPPED))
    raw = tomllib.loads(path.read_text())
    for _ in range(draw(st.integers(1, 3))):
        keys = _paths(raw)
        action = draw(st.sampled_from(["set", "delete", "add"]))
        if action == "delete" and keys:
            where = draw(st.sampled_from(keys))
            node = raw
            for part in where[:-1]:
                node = node[part]
            del node[where[-1]]
        else:
            tables = [()] + [k for k in keys if isinstance(_get(raw, k), dict)]
            parent = draw(st.sampled_from(tables))
            node = _get(raw, parent)
            name = (draw(st.sampled_from(list(node))) if action == "set" and node
                    else draw(st.sampled_from(["n", "dt", "type", "omega", "cycles", "extra",
                                               "model", "run", "analysis", "data"])))
            node[name] = draw(values)
    return path, raw


def _get(raw: dict, path: tuple[str, ...]):
    node = raw
    for part in path:
        node = node[part]
    return node


def _load_text(tmp: Path, text: str | bytes):
    file = tmp / "mutant.toml"
    file.write_bytes(text if isinstance(text, bytes) else text.encode())
    try:
        return load_scenario(file)
    except ScenarioError as exc:
        assert "\n" not in str(exc), "one line"
        return None


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.function_scoped_fixture])
@given(case=mutated())
def test_mutated_values_load_or_raise_scenario_error(case, tmp_path):
    _, raw = case
    try:
        text = dump_toml(raw)
    except TypeError:  # a value kind the writer of resolved scenarios does not emit
        return
    _load_text(tmp_path, text)


@st.composite
def corrupted(draw):
    data = bytearray(draw(st.sampled_from(SHIPPED)).read_bytes())
    for _ in range(draw(st.integers(1, 6))):
        op = draw(st.sampled_from(["flip", "insert", "delete", "truncate"]))
        at = draw(st.integers(0, max(len(data) - 1, 0)))
        if op == "flip" and data:
            data[at] = draw(st.integers(0, 255))
        elif op == "insert":
            data[at:at] = draw(st.binary(min_size=1, max_size=8))
        elif op == "delete" and data:
            del data[at:at + draw(st.integers(1, 16))]
        elif op == "truncate":
            del data[at:]
    return bytes(data)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.function_scoped_fixture])
@given(data=corrupted())
def test_corrupted_bytes_load_or_raise_scenario_error(data, tmp_path):
    _load_text(tmp_path, data)


def test_mutations_reach_both_outcomes(tmp_path):
    """The mutations above are not all rejected (nor all accepted): a sanity check."""
    ok = _load_text(tmp_path, dump_toml({**RAW[SHIPPED[0]], "seed": 3}))
    assert ok is not None and ok.seed == 3
    assert _load_text(tmp_path, dump_toml({**RAW[SHIPPED[0]], "seed": -3})) is None


@pytest.mark.slow
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(case=mutated(), data=corrupted())
def test_command_line_on_mutants_exits_0_or_2_without_traceback(case, data, tmp_path):
    try:
        text = dump_toml(case[1]).encode()
    except TypeError:
        text = b""
    files = []
    for k, content in enumerate((text, data)):
        file = tmp_path / f"mutant{k}.toml"
        file.write_bytes(content)
        files.append(str(file))
    for file in files:
        proc = subprocess.run([sys.executable, "-m", "hybridloop", "validate", file],
                              capture_output=True, text=True, cwd=tmp_path, timeout=120)
        assert proc.returncode in (0, 2), proc.stderr
        assert "Traceback" not in proc.stderr
        if proc.returncode == 2:
            assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_every_shipped_scenario_is_a_mutation_seed(path):
    assert load_scenario(path).name == RAW[path]["name"]
