"""The scenario files shipped with the package (``scenarios/`` in the source tree)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from ..core.errors import ScenarioError


def scenario_root() -> Path:
    return Path(str(resources.files("hybridloop.scenarios")))


def shipped_scenarios() -> list[tuple[str, str]]:
    """(name relative to the root without .toml, description) for each shipped file."""
    from .load import load_scenario

    out = []
    for path in sorted(scenario_root().rglob("*.toml")):
        name = path.relative_to(scenario_root()).with_suffix("").as_posix()
        out.append((name, load_scenario(path).data["description"]))
    return out


def find_scenario(name_or_path: str) -> Path:
    """A path as given if it exists, else a shipped scenario by name (``paper/fig2a``)."""
    path = Path(name_or_path)
    if path.exists():
        return path
    shipped = scenario_root() / (name_or_path.removesuffix(".toml") + ".toml")
    if shipped.exists():
        return shipped
    raise ScenarioError("no such file, nor a shipped scenario of that name "
                        "(see `hybridloop list`)", file=name_or_path)


def load_named(name_or_path: str, overrides: list[str] | None = None, *,
               force: bool = False):
    """``load_scenario`` of a path or shipped name (``find_scenario``); errors name what was
    typed (``paper/fig6_sarcomere``), not where the package is installed."""
    from .load import load_scenario

    return load_scenario(find_scenario(name_or_path), overrides, force=force,
                         shown=name_or_path)


def is_shipped(path: Path) -> bool:
    """Whether ``path`` is one of the installed shipped scenario files."""
    try:
        Path(path).resolve().relative_to(scenario_root().resolve())
    except ValueError:
        return False
    return True
