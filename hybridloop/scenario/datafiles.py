"""The data files a scenario names (``data.files``, ``data.activation.twitch``,
``length.file``, the recorded flow chart's recordings), and whether they exist beside it.

The shipped scenarios' data files are package data (folders under ``scenarios/examples/``
listed in ``pyproject.toml``), so an installed copy finds them. ``checkout_copy`` finds the
copy of a shipped scenario in a source checkout seen from the working directory, for a
scenario whose files exist only there (none of the shipped ones now)."""

from __future__ import annotations

from pathlib import Path

MARKER = ("pyproject.toml", "scenarios")
RECORDED_FLOWCHART_FILES = ("basis_A", "basis_B", "isometric", "work_loops", "isometric_A",
                            "isometric_B")  # a folder holding both is a hybridloop checkout


def missing_files(path: Path) -> list[str]:
    """Files the scenario at ``path`` names (relative to it) that do not exist."""
    from .load import load_scenario

    try:
        scenario = load_scenario(path)
    except Exception:  # a broken file is reported by validate, not by this lookup
        return []
    return [name for _, name in data_files(scenario.data) if not (path.parent / name).exists()]


def checkout_copy(name: str, start: Path | None = None) -> Path | None:
    """``<checkout>/scenarios/<name>.toml`` for the nearest checkout at or above ``start``
    (default: the working directory) whose copy finds its data files."""
    here = (start or Path.cwd()).resolve()
    for folder in (here, *here.parents):
        if all((folder / m).exists() for m in MARKER):
            candidate = folder / "scenarios" / f"{name}.toml"
            if candidate.is_file() and not missing_files(candidate):
                return candidate
    return None


def data_files(data: dict) -> list[tuple[str, str]]:
    """(key, relative path) of every file the scenario names."""
    out = []
    section = data.get("data") or {}
    if section.get("type") == "files":
        out += [(f"data.files[{i}]", name) for i, name in enumerate(section["files"])]
        act = section.get("activation") or {}
        if act.get("source") == "twitch-file" and act.get("twitch"):
            out.append(("data.activation.twitch", act["twitch"]))
    analysis = data.get("analysis") or {}
    if analysis.get("type") == "recorded-flowchart":
        for key in RECORDED_FLOWCHART_FILES:
            value = analysis.get(key) or []
            names = [value] if isinstance(value, str) else list(value)
            out += [(f"analysis.{key}" + (f"[{i}]" if isinstance(value, list) else ""), n)
                    for i, n in enumerate(names) if n]
    length = data.get("length") or {}
    if length.get("type") == "sampled" and length.get("file"):
        out.append(("length.file", length["file"]))
    return out
