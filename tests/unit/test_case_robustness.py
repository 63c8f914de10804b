"""Robustness of load_case against arbitrary documents, files, mutations and overrides (hypothesis)."""

from typing import Any

import tomli_w
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from rotors import PAPER_CASE as PAPER
from rotors import paper_dict
from rotorsweep.errors import CaseError, RotorsweepError
from rotorsweep.rotor.case import (
    Case,
    case_from_dict,
    load_case,
)

# --- robustness: anything TOML can hold either loads or raises CaseError ---------------------


toml_scalars = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.floats(),
    st.text(st.characters(exclude_categories=("Cs",)), max_size=12),
    st.datetimes(),
    st.dates(),
    st.times(),
)


toml_keys = st.one_of(
    st.sampled_from(["title", "material", "shaft", "bearing", "disk", "unbalance", "drive", "model", "run", "node", "z",
                     "mass", "kxx", "kyy", "length", "radius", "elements", "section", "kind", "torque", "order"]),
    st.text(st.characters(exclude_categories=("Cs",)), max_size=8),
)


toml_values = st.recursive(
    toml_scalars,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(toml_keys, inner, max_size=5),
    max_leaves=25,
)


toml_documents = st.dictionaries(toml_keys, toml_values, max_size=8)


def loads_or_case_error(load) -> None:
    try:
        assert isinstance(load(), Case)
    except CaseError as exc:
        message = str(exc)  # one line, safe on a terminal, whatever the document holds
        assert message and message.isprintable(), repr(message)


@settings(max_examples=150, deadline=None)
@given(toml_documents)
@example({"float": []})  # unknown keys named like pydantic's union members: once an IndexError
@example({"shaft": {"constrained-float": 1, "tuple[x]": 2}})
def test_arbitrary_documents_load_or_raise_case_error(document):
    loads_or_case_error(lambda: case_from_dict(document))


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(document=toml_documents)
def test_arbitrary_toml_files_load_or_raise_case_error(tmp_path, document):
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(document), encoding="utf-8")
    loads_or_case_error(lambda: load_case(path))


def leaf_paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path in a parsed TOML document, tables and values alike."""
    if isinstance(node, dict):
        children = node.items()
    elif isinstance(node, list):
        children = enumerate(node)
    else:
        return []
    paths = []
    for key, child in children:
        paths.append((*prefix, key))
        paths += leaf_paths(child, (*prefix, key))
    return paths


PAPER_PATHS = leaf_paths(paper_dict())


def mutate(data: dict, path: tuple, replacement: Any, delete: bool) -> None:
    parent = data
    for key in path[:-1]:
        parent = parent[key]
    if delete:
        del parent[path[-1]]
    else:
        parent[path[-1]] = replacement


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(PAPER_PATHS), toml_values, st.booleans()), min_size=1, max_size=4))
def test_mutated_paper_case_loads_or_raises_case_error(mutations):
    data = paper_dict()
    for path, replacement, delete in mutations:
        try:
            mutate(data, path, replacement, delete)
        except (KeyError, IndexError, TypeError):
            continue  # an earlier mutation removed or replaced this path
    loads_or_case_error(lambda: case_from_dict(data))


override_keys = st.lists(
    st.one_of(st.sampled_from(sorted({str(k) for p in PAPER_PATHS for k in p})), st.text(max_size=4)),
    min_size=1,
    max_size=4,
).map(".".join)


override_values = st.one_of(st.text(max_size=12), toml_scalars.map(lambda v: tomli_w.dumps({"v": v})[4:].strip()))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.one_of(st.tuples(override_keys, override_values).map("=".join), st.text(max_size=20)), max_size=3))
def test_arbitrary_overrides_load_or_raise_case_error(overrides):
    loads_or_case_error(lambda: load_case(PAPER, overrides))


def test_case_error_is_a_rotorsweep_error():
    assert issubclass(CaseError, RotorsweepError)
