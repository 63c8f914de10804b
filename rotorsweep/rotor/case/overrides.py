"""``--set KEY=VALUE`` overrides: dotted paths into a raw case, values parsed as TOML."""

from __future__ import annotations

import tomllib
from collections.abc import Mapping, Sequence
from copy import deepcopy
from typing import Any

from ...errors import InputError
from .keys import value_text


def _parse_value(raw: str) -> Any:
    """A ``--set`` value: a TOML value (``6e-3``, ``"motor"``, ``true``, ``[1, 2]``) or else the bare string."""
    try:
        parsed = tomllib.loads(f"value = {raw}")
    except tomllib.TOMLDecodeError:
        return raw
    return parsed["value"] if len(parsed) == 1 else raw


def _is_index(segment: str) -> bool:
    return segment.isascii() and segment.isdigit()


def _set_path(root: dict[str, Any], keys: list[str], value: Any, text: str) -> None:
    """Set ``value`` at the dotted ``keys`` of ``root``, creating missing tables; ``text`` names the override."""
    node: Any = root
    for depth, segment in enumerate(keys):
        here = ".".join(keys[:depth]) or "the case"
        if isinstance(node, list):
            if not _is_index(segment) or int(segment) >= len(node):
                entries = f"indices 0..{len(node) - 1}" if node else "no entries"
                raise InputError("overrides", text, f"{here} is an array with {entries}, so '{segment}' does not exist")
            key: str | int = int(segment)
        elif isinstance(node, dict):
            if _is_index(segment):
                raise InputError(
                    "overrides", text, f"{here} is a table, not an array; its keys are: {', '.join(node) or 'none'}"
                )
            key = segment
        else:
            raise InputError("overrides", text, f"{here} = {value_text(node)} is a value, not a table or an array")
        if depth == len(keys) - 1:
            node[key] = value
            return
        if isinstance(node, dict) and key not in node:
            if _is_index(keys[depth + 1]):
                raise InputError("overrides", text, f"the case has no {'.'.join(keys[: depth + 1])} array to index")
            node[key] = {}
        node = node[key]


def apply_overrides(data: Mapping[str, Any], overrides: Sequence[str]) -> dict[str, Any]:
    """A copy of raw case ``data`` with each ``KEY=VALUE`` override applied in order.

    KEY is a dotted path whose integer segments index arrays of tables from 0
    (``unbalance.0.mass``); VALUE is parsed as a TOML value, falling back to a bare string.
    """
    result = deepcopy(dict(data))
    for text in overrides:
        key, sep, raw = text.partition("=")
        keys = [k.strip() for k in key.split(".")]
        if not sep or not all(keys):
            raise InputError(
                "overrides", repr(text), "expected KEY=VALUE with a dotted KEY, e.g. unbalance.0.mass=6e-3"
            )
        _set_path(result, keys, _parse_value(raw.strip()), text)
    return result
