"""The invalid corpus (``tests/scenarios/invalid/``): each file's first line is
``# expect: <fragment of the one-line message>``; an optional second line
``# stage: validate`` says that loading accepts it and ``validate`` refuses its data files."""

from __future__ import annotations

from pathlib import Path

INVALID = sorted((Path(__file__).resolve().parents[1] / "scenarios" / "invalid").glob("*.toml"))


def header_lines(path: Path) -> list[str]:
    """The corpus file's leading comment lines, whatever its bytes (BOM, UTF-16, binary)."""
    data = path.read_bytes()
    text = data.decode("utf-16") if data[:2] in (b"\xff\xfe", b"\xfe\xff") else data.decode(
        "utf-8", "replace")
    return text.lstrip("\ufeff").splitlines()[:2]


def expected_fragment(path: Path) -> str:
    """What the one-line refusal of the file must contain."""
    first = header_lines(path)[0]
    assert first.startswith("# expect: "), f"{path.name} lacks its '# expect:' line"
    return first.removeprefix("# expect: ")


def stage(path: Path) -> str:
    """"load" (load_scenario refuses it) or "validate" (its data files are refused)."""
    lines = header_lines(path)
    return lines[1].removeprefix("# stage: ") if lines[1:] and lines[1].startswith(
        "# stage: ") else "load"
