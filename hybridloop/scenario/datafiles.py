"""The data files a scenario names (``data.files``, ``data.activation.twitch``,
``length.file``, the recorded flow chart's recordings), relative to the scenario file.

The shipped scenarios' data files are package data (folders under ``scenarios/examples/``
listed in ``pyproject.toml``), so an installed copy finds them wherever it runs
(``tests/test_shipped_data.py`` builds a wheel and checks every named file is in it)."""

from __future__ import annotations

RECORDED_FLOWCHART_FILES = ("basis_A", "basis_B", "isometric", "work_loops", "isometric_A",
                            "isometric_B")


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
    if analysis.get("type") == "fit":
        out += [(f"analysis.{group}[{i}].file", item["file"])
                for group in ("targets", "holdout")
                for i, item in enumerate(analysis.get(group) or []) if item.get("file")]
    length = data.get("length") or {}
    if length.get("type") == "sampled" and length.get("file"):
        out.append(("length.file", length["file"]))
    return out
