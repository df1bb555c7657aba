"""Which spec modules register scenario variants; imported once, on first validation.

Each spec module holds only schema (``Field``/``Variant``) and import paths, so loading
the catalogue never imports Taichi or matplotlib. It declares ``VARIANTS``: section name →
the variants it adds there.
"""

from __future__ import annotations

import importlib

from .schema import SECTIONS, TypedSection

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


def resolve(path: str):
    """Import ``"module:attr.attr"`` and return the object."""
    module_name, _, attr = path.partition(":")
    obj = importlib.import_module(module_name)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj
