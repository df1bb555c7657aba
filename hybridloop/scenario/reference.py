"""The scenario reference in Markdown, generated from the schema (``hybridloop schema``).

The README's reference is this output; a test checks that every key appears there.
"""

from __future__ import annotations

from pathlib import Path

from ..system.atomic import write_text
from .catalog import sections
from .schema import REQUIRED, RUN_FIELDS, TOP_LEVEL, Field


def _default(f: Field) -> str:
    if f.default is REQUIRED:
        return "required"
    if f.kind == "table":
        return "(table)"
    if isinstance(f.default, str):
        return f'"{f.default}"'
    if isinstance(f.default, bool):
        return "true" if f.default else "false"
    return repr(f.default)


def _rows(fields: dict[str, Field], prefix: str) -> list[str]:
    rows = []
    for key, f in fields.items():
        if f.kind == "table" and f.fields:
            rows.append(f"| `{prefix}{key}` | table | | {f.doc} |")
            rows.extend(_rows(dict(f.fields), f"{prefix}{key}."))
            continue
        doc = f.doc + (f" ({f.expected()})" if f.choices or f.lo is not None or
                       f.hi is not None else "")
        rows.append(f"| `{prefix}{key}` | {f.unit or '–'} | {_default(f)} | {doc} |")
    return rows


def schema_markdown() -> str:
    """Every key of every section and variant: unit, default and meaning."""
    head = "| key | unit | default | meaning |\n|---|---|---|---|"
    out = ["#### Top level", head, *_rows(TOP_LEVEL, ""), "", "#### `[run]`", head,
           *_rows(RUN_FIELDS, "run.")]
    for name, section in sections().items():
        default = f" (default type: `{section.default_type}`)" if section.default_type else ""
        out += ["", f"#### `[{name}]`: {section.doc}{default}"]
        for vname, variant in sorted(section.variants.items()):
            out += ["", f"`type = \"{vname}\"`: {variant.doc}"
                    + (f". Model default `run` values: {dict(variant.run_defaults)}"
                       if variant.run_defaults else "")]
            if variant.fields:
                out += ["", head, *_rows(dict(variant.fields), f"{name}.")]
    return "\n".join(out)


START, END = "<!-- schema:start -->", "<!-- schema:end -->"


def readme_block(text: str) -> str:
    """The reference currently between the markers of a README text."""
    if START not in text or END not in text:
        raise ValueError(f"the README lacks the markers {START} ... {END}")
    return text.split(START, 1)[1].split(END, 1)[0].strip()


def update_readme(path: Path) -> None:
    text = path.read_text()
    readme_block(text)  # checks the markers
    head, rest = text.split(START, 1)
    tail = rest.split(END, 1)[1]
    write_text(path, f"{head}{START}\n{schema_markdown()}\n{END}{tail}")
