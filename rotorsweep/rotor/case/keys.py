"""Case keys: the schema walk of a dotted key, its unit, and a value as text."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any, get_args, get_origin

from pydantic import BaseModel
from pydantic.fields import FieldInfo

from ...errors import CaseError
from .schema import Case


def value_text(value: Any, limit: int | None = None, compact: bool = False) -> str:
    """A value as TOML writes it (``compact``: without spaces and quotes, for file names), shortened to ``limit``.

    >>> value_text({"kind": "motor", "speeds": [1.0, 2.5], "on": True})
    '{kind = "motor", speeds = [1.0, 2.5], on = true}'
    >>> value_text({"kind": "motor", "speeds": [1.0, 2.5]}, compact=True)
    '{kind=motor,speeds=[1.0,2.5]}'
    """
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, str):
        text = value if compact else json.dumps(value, ensure_ascii=False)
    elif isinstance(value, Mapping):
        parts = (f"{k}{'=' if compact else ' = '}{value_text(v, limit, compact)}" for k, v in value.items())
        text = "{" + ("," if compact else ", ").join(parts) + "}"
    elif isinstance(value, (list, tuple)):
        text = "[" + ("," if compact else ", ").join(value_text(v, limit, compact) for v in value) + "]"
    else:
        text = str(value)
    return text if limit is None or len(text) <= limit else text[: limit - 3] + "..."


def table_of(annotation: Any) -> type[BaseModel] | None:
    """The model class of a table field or of an array-of-tables field, else None."""
    if get_origin(annotation) is tuple:
        annotation = get_args(annotation)[0]
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return None


def field_at(loc: tuple[str | int, ...]) -> tuple[FieldInfo | None, bool]:
    """The field a pydantic error location points at, and whether it points into an array item."""
    model: type[BaseModel] | None = Case
    info, item = None, False
    for part in loc:
        if isinstance(part, int):
            item = True
            continue
        if model is None or part not in model.model_fields:
            return None, False
        info, item = model.model_fields[part], False
        model = table_of(info.annotation)
    return info, item


def key_unit(key: str) -> str:
    """The SI unit of the case key ``key`` (a ``--set`` path) from the schema; ``"1"`` if it has none.

    >>> key_unit("unbalance.0.mass"), key_unit("drive.torque"), key_unit("model.order")
    ('kg', 'N m', '1')
    """
    segments = tuple(int(s) if s.isascii() and s.isdigit() else s for s in key.split("."))
    info, _ = field_at(segments)
    if info is None:
        raise CaseError(f"unknown key '{key}'")
    return (info.json_schema_extra or {}).get("unit", "1")
