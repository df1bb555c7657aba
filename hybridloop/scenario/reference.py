"""The scenario reference in Markdown, generated from the schema (``hybridloop schema``).

The README's reference is this output; a test checks that every key appears there. The
README's list of model types (``model_types_markdown``) comes from the same registry.
"""

from __future__ import annotations

from pathlib import Path

from ..system.atomic import write_text
from .catalog import model_types, model_variant, sections
from .schema import CAPABILITIES, REQUIRED, RUN_FIELDS, TOP_LEVEL, Field
from .sweep_table import REFERENCE as SWEEP_REFERENCE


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
                       if variant.run_defaults else "")
                    + (f". {_capabilities(variant)}" if name == "model" else "")]
            if variant.fields:
                out += ["", head, *_rows(dict(variant.fields), f"{name}.")]
    out += ["", "#### `[sweep]`: many runs of the scenario over axes of its keys "
            "(`hybridloop sweep`; [docs/sweeps.md](sweeps.md))", "", head,
            *(f"| `sweep.{key}` | – | {default} | {doc} |"
              for key, default, doc in SWEEP_REFERENCE)]
    return "\n".join(out)


def _capabilities(variant) -> str:
    can = ", ".join(f"`{c}`" for c in CAPABILITIES if c in variant.capabilities) or "none"
    return f"Capabilities: {can}; cost model: {variant.cost}"


_COST_WORDS = {"closed-form": "closed form", "switched": "", "mean-field": "mean field",
               "monte-carlo": "Monte Carlo"}


def model_types_markdown() -> str:
    """One line: every model type with its capabilities and cost model, from the registry
    (``Variant.capabilities``, ``Variant.cost``), types of equal capabilities together."""
    groups: dict[tuple, list[str]] = {}
    for name in model_types():
        variant = model_variant(name)
        words = [c for c in CAPABILITIES if c in variant.capabilities]
        words += [w for w in [_COST_WORDS.get(variant.cost or "", "")] if w]
        groups.setdefault(tuple(words), []).append(name)
    parts = [", ".join(f"`{n}`" for n in names) + ": " + ", ".join(words)
             for words, names in groups.items()]
    return ("**Model types** (capabilities from `hybridloop.scenario.catalog.model_types`): "
            + "; ".join(parts) + ".")


START, END = "<!-- schema:start -->", "<!-- schema:end -->"
MODELS_START, MODELS_END = "<!-- model-types:start -->", "<!-- model-types:end -->"


def readme_block(text: str, start: str = START, end: str = END) -> str:
    """The generated text currently between the markers of a README text."""
    if start not in text or end not in text:
        raise ValueError(f"the README lacks the markers {start} ... {end}")
    return text.split(start, 1)[1].split(end, 1)[0].strip()


def update_readme(path: Path) -> None:
    """Rewrite the generated blocks of ``path``: the reference between the schema markers
    and the model types between the model-types markers (whichever it has; at least one)."""
    text = path.read_text()
    blocks = [(START, END, schema_markdown), (MODELS_START, MODELS_END, model_types_markdown)]
    present = [b for b in blocks if b[0] in text and b[1] in text]
    if not present:
        readme_block(text)  # names the markers it lacks
    for start, end, make in present:
        head, rest = text.split(start, 1)
        text = f"{head}{start}\n{make()}\n{end}{rest.split(end, 1)[1]}"
    write_text(path, text)
