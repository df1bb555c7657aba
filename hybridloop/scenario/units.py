"""The unit of a scenario key, from the schema: axis labels of sweeps and continuations."""

from __future__ import annotations

from typing import Any

from .catalog import sections
from .schema import RUN_FIELDS, TOP_LEVEL, Field


def key_unit(data: Any, key: str) -> str:
    """The unit the schema gives the dotted ``key`` of a resolved scenario (``data`` its
    dict or a ``Scenario``), ``""`` where the key has none or is not a scenario key."""
    section, _, rest = key.partition(".")
    if not rest:
        field = TOP_LEVEL.get(section)
        return field.unit if field else ""
    if section == "run":
        fields: dict[str, Field] | None = RUN_FIELDS
    else:
        typed = sections().get(section)
        table = data.get(section) if hasattr(data, "get") else None
        variant = typed.variants.get(table.get("type")) if typed and isinstance(
            table, dict) else None
        fields = dict(variant.fields) if variant else None
    *parents, last = rest.split(".")
    for name in parents:
        field = (fields or {}).get(name)
        fields = dict(field.fields) if field is not None and field.fields else None
    field = (fields or {}).get(last)
    return field.unit if field else ""
