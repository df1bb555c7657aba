"""Scenario files: strict loading, ``--set`` overrides, the resolved scenario and its protocols."""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core import argcheck as _argcheck
from ..core import protocol as proto
from ..core.errors import ScenarioError
from .catalog import resolve, sections
from .schema import RUN_FIELDS, TOP_LEVEL, check_table, run_default
from .sweep_table import check_sweep

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

_TYPED = ("model", "length", "stimulus", "analysis", "data")


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: every default filled in (``data``), and where it came from."""

    data: dict[str, Any]
    source: Path | None = None

    @property
    def name(self) -> str:
        return self.data["name"]

    @property
    def seed(self) -> int:
        return self.data["seed"]

    @property
    def base_dir(self) -> Path:
        """Folder that relative paths in the scenario are taken from."""
        return self.source.parent if self.source else Path.cwd()

    def __getitem__(self, section: str) -> dict[str, Any]:
        return self.data[section]

    def get(self, dotted: str, default: Any = None) -> Any:
        node: Any = self.data
        for part in dotted.split("."):
            if not isinstance(node, dict) or part not in node:
                return default
            node = node[part]
        return node

    def replace(self, **overrides: Any) -> Scenario:
        """A new validated scenario with dotted-key overrides (``{"model.n": 1000}``)."""
        raw = copy.deepcopy(self.data)
        for key, value in overrides.items():
            set_dotted(raw, key, value)
        return validate(raw, source=self.source)

    @property
    def taichi_arch(self) -> str | None:
        """``run.arch`` for ``init_taichi``: None for the default CPU backend."""
        arch = self.data["run"]["arch"]
        return None if arch == "cpu" else arch

    def length_protocol(self) -> proto.Length:
        """The imposed length (built once: a sampled length reads its file here)."""
        return self._memo("length", lambda: build_length(self.data["length"], self.base_dir))

    def stimulus_protocol(self) -> proto.Stimulus:
        return self._memo("stimulus", lambda: build_stimulus(self.data["stimulus"],
                                                             self.length_protocol().omega))

    def _memo(self, name: str, build):
        # protocols are immutable and the scenario is frozen: build each once
        cache = self.__dict__.setdefault("_protocols", {})
        if name not in cache:
            cache[name] = build()
        return cache[name]

    def model(self):
        """The model object named by ``[model] type`` (imported on demand)."""
        variant = sections()["model"].variants[self.data["model"]["type"]]
        if variant.factory is None:
            raise ScenarioError("this model type cannot be simulated", key="model.type",
                                file=str(self.source) if self.source else None)
        return resolve(variant.factory)(self)

    def to_toml(self) -> str:
        return dump_toml(self.data)


def load_scenario(path: str | Path, overrides: list[str] | None = None, *,
                  force: bool = False, shown: str | None = None) -> Scenario:
    """Read, override (``KEY=VALUE`` strings, values in TOML syntax) and validate a file.

    Raises ``ScenarioError`` whose message is one line naming the file (``shown``, e.g. the
    shipped name the user typed, else the path) and the key; also when the run would need
    more memory than the machine has or more work than any sensible run
    (``scenario.estimate``), unless ``force``.
    """
    overrides = _argcheck.overrides(overrides)
    path = Path(path)
    where = shown or str(path)
    from ..system.textio import MAX_SCENARIO_BYTES, read_text

    text = read_text(path, _file_error(where), what="scenario file",
                     max_bytes=MAX_SCENARIO_BYTES)
    return scenario_from_text(text, source=path, overrides=overrides or (), shown=where,
                              force=force)


def scenario_from_text(text: str, *, source: str | Path | None = None,
                       overrides: Sequence[str] | Mapping[str, Any] = (),
                       shown: str | None = None, resources: bool = True,
                       force: bool = False) -> Scenario:
    """The one way from TOML text to a validated ``Scenario``.

    ``overrides``: ``KEY=VALUE`` strings (``--set``; values in TOML syntax) or a mapping of
    dotted keys to values (a sweep point's). ``source`` is the file the text stands for
    (relative paths inside it are taken from its folder); errors name ``shown`` (else
    ``source``). ``resources``: refuse what ``scenario.estimate`` refuses (unless
    ``force``); a worker re-reading a scenario its client already checked skips it.
    """
    source = Path(source) if source is not None else None
    where = shown or (str(source) if source is not None else None)
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"malformed TOML: {exc}", file=where) from None
    except RecursionError:  # tomllib recurses once per nesting level
        raise ScenarioError("malformed TOML: arrays or tables nested too deep (thousands of "
                            "levels; a scenario needs at most a few)", file=where) from None
    pairs = (overrides.items() if isinstance(overrides, Mapping)
             else (parse_override(item) for item in overrides))
    try:
        given = []
        for key, value in pairs:
            set_dotted(raw, key, value)
            given.append(key)
        scenario = validate(raw, source=source)
    except ScenarioError as exc:
        how = "overridden" if isinstance(overrides, Mapping) else "set by --set"
        err = _named_override(exc, given, raw, how)
        raise (err.in_file(where) if where else err) from None
    except RecursionError:
        raise ScenarioError("values nested too deep (a scenario needs at most a few levels)",
                            file=where) from None
    if resources:
        from .estimate import check_resources

        check_resources(scenario, force=force, shown=where)
    return scenario


def _named_override(exc: ScenarioError, given: list[str], raw: dict[str, Any],
                    how: str) -> ScenarioError:
    """The error to show when validation failed: an override the schema cannot place is
    what the user typed, so it is named (``--set model.bogus=1``, or a key set in a section
    the file lacks), else the validation error itself."""
    if exc.key in given:
        return exc
    for key in given:
        problem = _misplaced(raw, key, how)
        if problem:
            return ScenarioError(problem, key=key)
    return exc


def _misplaced(raw: dict[str, Any], key: str, how: str) -> str | None:
    """Why the dotted ``key`` has no place in the schema (None if it has, or if the schema's
    own error says it better)."""
    section, *rest = key.split(".")
    if not rest:
        return None
    if section == "run":
        fields = RUN_FIELDS
    elif section in _TYPED:
        typed = sections()[section]
        type_name = raw[section].get("type", typed.default_type)
        if type_name is None:
            return (f"{how}, but the scenario has no [{section}] table: set "
                    f"{section}.type too (one of {', '.join(sorted(typed.variants))})")
        if type_name not in typed.variants or rest == ["type"]:
            return None
        fields = typed.variants[type_name].fields
    else:
        return None
    for i, part in enumerate(rest):
        spec = fields.get(part)
        if spec is None:
            where = ".".join([section, *rest[:i]])
            return (f"unknown key {how} (allowed in [{where}]: "
                    f"{', '.join(fields) or 'none'})")
        if spec.kind != "table":
            return None
        fields = spec.fields or {}
    return None


def toml_value(text: str) -> Any:
    """A value in TOML syntax (``50000``, ``[1, 2]``, ``"a"``, ``true``); text that is not
    TOML is the string itself (``--set name=fast``)."""
    try:
        return tomllib.loads(f"v = {text.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        return text.strip()


def _file_error(where: str):
    def error(message: str, line: int | None = None) -> ScenarioError:
        return ScenarioError(message if line is None else f"line {line}: {message}",
                             file=where)
    return error


def parse_override(item: str) -> tuple[str, Any]:
    """``"model.n=50000"`` → ``("model.n", 50000)``; a value that is not TOML is a string."""
    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise ScenarioError(f"--set expects KEY=VALUE with a dotted key, got {item!r}")
    return key, toml_value(text)


def set_dotted(raw: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    node = raw
    for part in parts[:-1]:
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise ScenarioError("cannot set a key inside a value that is not a table",
                                key=key)
        node = child
    node[parts[-1]] = value


def validate(raw: dict[str, Any], source: Path | None = None) -> Scenario:
    """Check a parsed scenario against the schema and fill every default."""
    catalogue = sections()
    top_fields = {**TOP_LEVEL}
    unknown = [k for k in raw if k not in top_fields and k not in _TYPED
               and k not in ("run", "sweep")]
    if unknown:
        allowed = ", ".join([*top_fields, *_TYPED, "run", "sweep"])
        raise ScenarioError(f"unknown key (allowed at the top level: {allowed})", key=unknown[0])
    data = check_table({k: v for k, v in raw.items() if k in top_fields}, top_fields, "")
    # Sections that are present are checked first, so the most specific error wins.
    for name in _TYPED:
        if name in raw:
            data[name] = catalogue[name].validate(raw[name])
    if "analysis" not in data:
        data["analysis"] = catalogue["analysis"].validate({})
    data["run"] = _validate_run(raw.get("run", {}), data.get("model"))
    _check_consistency(data)
    _run_checks(data, [n for n in _TYPED if n != "analysis" and n in data])
    needs = catalogue["analysis"].variants[data["analysis"]["type"]].needs
    for name in needs:
        if name not in data:
            if catalogue[name].default_type is None:
                raise ScenarioError(f"missing required table [{name}] (analysis "
                                    f"'{data['analysis']['type']}' needs it)", key=name)
            data[name] = catalogue[name].validate({})
    _run_checks(data, ["analysis"])
    if "sweep" in raw:  # its shape only; `hybridloop sweep` expands and checks the points
        data["sweep"] = check_sweep(raw["sweep"])
    return Scenario(data, source)


def _run_checks(data: dict[str, Any], names: list[str]) -> None:
    """Cross-field rules of the chosen variants (``Variant.check``)."""
    for name in names:
        variant = sections()[name].variants[data[name]["type"]]
        if variant.check:
            resolve(variant.check)(data[name], data)


def _validate_run(raw: Any, model: dict[str, Any] | None) -> dict[str, Any]:
    if not isinstance(raw, dict):
        raise ScenarioError("expected a table", key="run")
    fields = dict(RUN_FIELDS)
    if model is not None:
        variant = sections()["model"].variants[model["type"]]
        for key in variant.run_defaults:
            fields[key] = _with_default(fields[key], run_default(variant, key, model))
    return check_table(raw, fields, "run")


def _with_default(spec, default):
    from dataclasses import replace

    return replace(spec, default=default)


def _check_consistency(data: dict[str, Any]) -> None:
    stim = data.get("stimulus")
    if stim and stim["type"] == "pulse-train" and math.isclose(stim["on"] % 360, stim["off"] % 360):
        raise ScenarioError(f"the pulse train is never on: on = off = {stim['on']:g} degrees "
                            "(choose two different phases)", key="stimulus.off")


def build_length(spec: dict[str, Any], base_dir: Path) -> proto.Length:
    kind = spec["type"]
    if kind == "sine":
        return proto.SineLength(spec["amplitude"], spec["omega"], spec["offset"])
    if kind == "isometric":
        return proto.IsometricLength(spec["offset"], spec["omega"])
    times, values = _samples(spec, base_dir, "length")
    return proto.SampledLength(tuple(times), tuple(values), spec["omega"] or None)


def build_stimulus(spec: dict[str, Any], omega: float | None) -> proto.Stimulus:
    kind = spec["type"]
    if kind == "constant":
        return proto.ConstantStimulus(spec["value"])
    if kind in ("pulse-train", "spikes") and not omega:
        raise ScenarioError("needs a length cycle: set length.omega", key="stimulus.type")
    if kind == "pulse-train":
        return proto.PulseTrain(spec["high"], spec["low"], math.radians(spec["on"]),
                                math.radians(spec["off"]), omega)
    if kind == "spikes":
        return proto.SpikeTrain(math.radians(spec["first"]), spec["count"], spec["interval"],
                                omega)
    return proto.SampledStimulus(tuple(spec["times"]), tuple(spec["values"]), omega)


def _samples(spec: dict[str, Any], base_dir: Path, section: str) -> tuple[np.ndarray, np.ndarray]:
    if spec.get("file"):
        from ..system.samplefile import read_samples

        return read_samples(base_dir / spec["file"], f"{section}.file")
    if len(spec["times"]) != len(spec["values"]):
        raise ScenarioError("times and values differ in length", key=f"{section}.values")
    return np.asarray(spec["times"]), np.asarray(spec["values"])


def dump_toml(data: dict[str, Any]) -> str:
    """The resolved scenario as TOML (tomli-w); an unset optional key (None) is left out, so
    reading the file back leaves it unset."""
    import tomli_w

    return tomli_w.dumps(_plain(data))


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items() if v is not None}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value
