"""Case files: TOML read and write, validation into a :class:`Case`, and the case hash."""

from __future__ import annotations

import hashlib
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import ValidationError

from ...errors import CaseError
from .messages import first_problem
from .overrides import apply_overrides
from .schema import Case


def read_toml(path: str | Path) -> dict[str, Any]:
    """The TOML document in ``path``; unreadable or malformed files raise CaseError."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise CaseError(f"case file not found: {path}") from None
    except UnicodeDecodeError as exc:
        raise CaseError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise CaseError(f"cannot read case file {path}: {exc.strerror or exc}") from None
    try:
        return tomllib.loads(text.removeprefix("\ufeff"))  # a byte-order mark is not part of the document
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{path}: invalid TOML: {exc}") from None
    except RecursionError:
        raise CaseError(f"{path}: invalid TOML: arrays or tables nested too deeply for a case") from None


def case_from_dict(data: Mapping[str, Any]) -> Case:
    """Validate a raw case (as parsed from TOML) into a :class:`Case`; problems raise CaseError."""
    try:
        return Case.model_validate(data)
    except ValidationError as exc:
        raise CaseError(first_problem(exc)) from None


def load_case(path: str | Path, overrides: Sequence[str] = ()) -> Case:
    """Read the TOML case file ``path``, apply ``KEY=VALUE`` overrides, and validate it."""
    return case_from_dict(apply_overrides(read_toml(path), overrides))


def case_to_dict(case: Case) -> dict[str, Any]:
    """The resolved case as TOML-ready data: every default filled in, unset optional keys left out."""
    return case.model_dump(mode="json", exclude_none=True)


def case_to_toml(case: Case) -> str:
    """The resolved case as a TOML document that :func:`load_case` reads back to an equal case."""
    return tomli_w.dumps(case_to_dict(case))


def case_hash(case: Case) -> str:
    """SHA-256 (hex) of the resolved case's canonical TOML; equal cases have equal hashes."""
    return hashlib.sha256(case_to_toml(case).encode("utf-8")).hexdigest()
