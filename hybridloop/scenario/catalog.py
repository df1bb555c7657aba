"""Which spec modules register scenario variants; imported once, on first validation.

Each spec module holds only schema (``Field``/``Variant``) and import paths, so loading
the catalogue never imports Taichi or matplotlib. It declares ``VARIANTS``: section name →
the variants it adds there.
"""

from __future__ import annotations

import importlib

from .schema import CAPABILITIES, SECTIONS, TypedSection, Variant

SPEC_MODULES = (
    "hybridloop.scenario.specs.core",
    "hybridloop.scenario.specs.crossbridge",
    "hybridloop.scenario.specs.switched",
    "hybridloop.scenario.specs.data",
    "hybridloop.scenario.specs.flowchart",
    "hybridloop.scenario.specs.recorded_flowchart",
    "hybridloop.scenario.specs.continuation",
    "hybridloop.scenario.specs.meanfield",
    "hybridloop.scenario.specs.characterize",
    "hybridloop.scenario.specs.fit",
)

_loaded = False


def sections() -> dict[str, TypedSection]:
    """The typed sections with every registered variant."""
    global _loaded
    if not _loaded:
        for name in SPEC_MODULES:
            for section, variants in importlib.import_module(name).VARIANTS.items():
                for variant in variants:
                    SECTIONS[section].add(variant)
        _loaded = True
    return SECTIONS


def model_types(capability: str | None = None) -> tuple[str, ...]:
    """The registered ``[model]`` types, sorted; with ``capability`` (a key of
    ``schema.CAPABILITIES``: "switched", "continuation", "flowchart") only those that have it."""
    if capability is not None and capability not in CAPABILITIES:
        raise ValueError(f"capability: expected one of {', '.join(CAPABILITIES)}, got "
                         f"{capability!r}")
    variants = sections()["model"].variants
    return tuple(sorted(name for name, v in variants.items()
                        if capability is None or capability in v.capabilities))


def model_variant(name: str) -> Variant:
    """The registered ``Variant`` of ``[model] type = name`` (``KeyError`` if none)."""
    return sections()["model"].variants[name]


def resolve(path: str):
    """Import ``"module:attr.attr"`` and return the object."""
    module_name, _, attr = path.partition(":")
    obj = importlib.import_module(module_name)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj
