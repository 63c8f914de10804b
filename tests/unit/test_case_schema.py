"""Case schema, overrides and round trips through the resolved TOML."""

import re
import tomllib
from typing import Any

import pytest
from pydantic import BaseModel, ValidationError

from rotors import PAPER_CASE as PAPER
from rotors import ROOT, paper_dict
from rotorsweep.errors import CaseError
from rotorsweep.rotor.case import (
    Case,
    Drive,
    ShaftSection,
    apply_overrides,
    case_from_dict,
    case_hash,
    case_to_dict,
    case_to_toml,
    load_case,
)


def sectioned_dict() -> dict[str, Any]:
    data = paper_dict()
    data["shaft"] = {
        "section": [
            {"length": 0.4, "radius": 0.03, "elements": 4},
            {"length": 0.8, "radius": 0.025, "inner_radius": 0.01, "elements": 6},
        ]
    }
    return data


def test_paper_case_has_the_table2_values():
    case = load_case(PAPER)
    assert case.title == "Aluminium shaft on soft bearings (paper, Table 2)"
    assert (case.material.density, case.material.youngs_modulus) == (2700.0, 70e9)
    assert (case.shaft.length, case.shaft.radius, case.shaft.inner_radius, case.shaft.elements) == (1.2, 0.025, 0.0, 10)
    assert [b.node for b in case.bearing] == [1, 11]
    assert all((b.kxx, b.kyy, b.cxx, b.cyy, b.kxy, b.cyx) == (1e5, 1e5, 20.0, 20.0, 0.0, 0.0) for b in case.bearing)
    assert case.disk == ()
    (unbalance,) = case.unbalance
    assert (unbalance.node, unbalance.z, unbalance.mass, unbalance.eccentricity, unbalance.angle) == (
        2, None, 3e-3, 0.025, 0.0,
    )
    assert case.drive == Drive(kind="torque", torque=0.1)
    assert case.model.order == 4
    assert (case.run.duration, case.run.output_rate, case.run.rtol, case.run.atol) == (30.0, 2000.0, 1e-6, 1e-7)
    assert (case.run.method, case.run.integrator, case.run.cutoff_ratio, case.run.chunk) == ("auto", "auto", 1.5, 1.0)
    assert (case.modes.max_speed, case.modes.speeds, case.modes.count) == (3000.0, 61, 8)
    assert (case.verdict.band, case.verdict.capture_fraction, case.verdict.capture_revolutions) == (0.15, 0.1, 20.0)


def test_case_is_frozen():
    case = load_case(PAPER)
    with pytest.raises(ValidationError):
        case.material.density = 1.0


def test_uniform_shaft_is_one_section():
    shaft = load_case(PAPER).shaft
    assert shaft.sections() == (ShaftSection(length=1.2, radius=0.025, elements=10),)
    assert (shaft.total_length, shaft.total_elements) == (1.2, 10)


def test_sectioned_shaft_totals_and_node_range():
    case = case_from_dict(sectioned_dict())
    assert [s.inner_radius for s in case.shaft.sections()] == [0.0, 0.01]
    assert (case.shaft.total_length, case.shaft.total_elements) == (pytest.approx(1.2, rel=1e-15), 10)
    assert case_from_dict(apply_overrides(sectioned_dict(), ["bearing.1={z=1.2, kxx=1, kyy=1}"])).bearing[1].z == 1.2
    with pytest.raises(CaseError, match=re.escape("bearing.1.node = 12 is outside 1..11 (the shaft has 10 elements)")):
        case_from_dict(apply_overrides(sectioned_dict(), ["bearing.1.node=12"]))


def test_location_by_z_is_checked_against_the_shaft_length():
    data = paper_dict()
    data["disk"] = [{"z": 1.2, "mass": 1.0, "polar_inertia": 1e-3, "diametral_inertia": 5e-4}]
    assert case_from_dict(data).disk[0].z == 1.2
    data["disk"][0]["z"] = 1.25
    with pytest.raises(CaseError, match=r"disk\.0\.z = 1\.25 m is outside 0\.\.1\.2 m"):
        case_from_dict(data)


def test_missing_drive_is_valid_until_a_run_requires_it():
    data = paper_dict()
    del data["drive"]
    case = case_from_dict(data)
    assert case.drive == Drive()
    with pytest.raises(CaseError, match=re.escape("drive: give drive.torque (N m) or drive.acceleration (rad/s^2)")):
        case.require_drive()
    assert load_case(PAPER).require_drive().torque == 0.1


@pytest.mark.parametrize(
    ("drive", "expected"),
    [
        ({"kind": "torque", "acceleration": 50.0}, Drive(acceleration=50.0)),
        ({"kind": "speed"}, Drive(kind="speed", acceleration=0.0)),
        ({"kind": "speed", "acceleration": 10.0, "initial_speed": 5.0}, Drive(kind="speed", acceleration=10.0, initial_speed=5.0)),
        ({"kind": "motor", "stall_torque": 0.2, "no_load_speed": 2000.0}, Drive(kind="motor", stall_torque=0.2, no_load_speed=2000.0)),
    ],
)
def test_drive_kinds(drive, expected):
    data = paper_dict()
    data["drive"] = drive
    assert case_from_dict(data).require_drive() == expected


@pytest.mark.parametrize(
    ("drive", "message"),
    [
        ({"torque": 0.1, "acceleration": 50.0}, "give drive.torque (N m) or drive.acceleration (rad/s^2), not both"),
        ({"kind": "speed", "torque": 0.1}, 'drive.torque is not used with drive.kind = "speed"'),
        ({"kind": "motor", "stall_torque": 0.2}, 'drive.kind = "motor" needs drive.no_load_speed'),
        ({"kind": "motor", "stall_torque": 0.2, "no_load_speed": 9.0, "acceleration": 1.0}, "drive.acceleration is not used"),
        ({"torque": 0.1, "stall_torque": 0.2}, 'drive.stall_torque is not used with drive.kind = "torque"'),
    ],
)
def test_drive_rules(drive, message):
    data = paper_dict()
    data["drive"] = drive
    with pytest.raises(CaseError, match=re.escape(message)):
        case_from_dict(data)


def round_trip(case: Case) -> Case:
    return case_from_dict(tomllib.loads(case_to_toml(case)))


@pytest.mark.parametrize(
    "overrides",
    [
        [],
        ["drive.kind=motor", "drive.torque=1", "drive={kind='motor', stall_torque=0.2, no_load_speed=2e3}"],
        ["drive={kind='speed', acceleration=20.0}", "unbalance.0={z=0.3, mass=1e-3, eccentricity=0.01}"],
        ["model.order=2", "run.method=modal", "run.integrator=Radau", "bearing.0.kxy=-3e4", "title=''"],
    ],
)
def test_round_trip_through_resolved_toml(overrides):
    case = load_case(PAPER, overrides)
    assert round_trip(case) == case
    assert case_hash(round_trip(case)) == case_hash(case)


def test_round_trip_of_a_sectioned_shaft_with_a_disk():
    data = sectioned_dict()
    data["disk"] = [{"node": 5, "mass": 2.0, "polar_inertia": 2e-3, "diametral_inertia": 1e-3}]
    case = case_from_dict(data)
    resolved = case_to_dict(case)
    assert set(resolved["shaft"]) == {"section"}  # the default beam is left out, so the case hash is as before
    assert resolved["disk"][0] == {"node": 5, **data["disk"][0]}
    assert round_trip(case) == case


def test_resolved_case_has_all_defaults_and_no_nulls():
    resolved = case_to_dict(load_case(PAPER))
    assert resolved["run"]["atol"] == 1e-7
    assert resolved["verdict"] == {"band": 0.15, "capture_fraction": 0.1, "capture_revolutions": 20.0}
    assert resolved["bearing"][0]["cyx"] == 0.0
    assert "acceleration" not in resolved["drive"] and "z" not in resolved["unbalance"][0]


def test_hash_changes_with_the_case():
    assert case_hash(load_case(PAPER)) == case_hash(load_case(PAPER))
    assert case_hash(load_case(PAPER, ["unbalance.0.mass=6e-3"])) != case_hash(load_case(PAPER))
    assert re.fullmatch(r"[0-9a-f]{64}", case_hash(load_case(PAPER)))


@pytest.mark.parametrize(
    ("override", "path", "value"),
    [
        ("unbalance.0.mass=6e-3", ("unbalance", 0, "mass"), 6e-3),
        ("bearing.1.kxx=2e5", ("bearing", 1, "kxx"), 2e5),
        ("drive.kind=motor", ("drive", "kind"), "motor"),
        ('title="a = b"', ("title",), "a = b"),
        ("title = My rotor ", ("title",), "My rotor"),
        ("model.order=2", ("model", "order"), 2),
        ("run.flag=true", ("run", "flag"), True),
        ("shaft.list=[1, 2.5]", ("shaft", "list"), [1, 2.5]),
        ("verdict.band=0.2", ("verdict", "band"), 0.2),
    ],
)
def test_override_sets_a_parsed_value(override, path, value):
    data = apply_overrides(paper_dict(), [override])
    for key in path:
        data = data[key]
    assert data == value and type(data) is type(value)


def test_overrides_do_not_touch_the_input():
    original = paper_dict()
    apply_overrides(original, ["unbalance.0.mass=1", "bearing.1.kxx=1"])
    assert original == paper_dict()


def test_override_of_a_sectioned_shaft():
    case = case_from_dict(apply_overrides(sectioned_dict(), ["shaft.section.1.radius=0.02"]))
    assert case.shaft.section[1].radius == 0.02


def test_override_creates_a_missing_table():
    data = paper_dict()
    del data["drive"]
    assert case_from_dict(apply_overrides(data, ["drive.acceleration=50"])).drive == Drive(acceleration=50.0)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("unbalance.0.mass", "expected KEY=VALUE"),
        ("unbalance..mass=1", "expected KEY=VALUE"),
        ("bearing.2.kxx=1", "bearing is an array with indices 0..1, so '2' does not exist"),
        ("bearing.x.kxx=1", "bearing is an array with indices 0..1, so 'x' does not exist"),
        ("shaft.0.radius=1", "shaft is a table, not an array; its keys are: length, radius, elements"),
        ("shaft.radius.outer=1", "shaft.radius = 0.025 is a value, not a table or an array"),
        ("disk.0.mass=1", "the case has no disk array to index"),
    ],
)
def test_bad_override_names_the_path(override, message):
    with pytest.raises(CaseError, match=re.escape(message)):
        apply_overrides(paper_dict(), [override])


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("bearing.1.kyyy=1", "unknown key 'bearing.1.kyyy'; did you mean 'kyy'?"),
        ("drive.qqq=1", "unknown key 'drive.qqq'; allowed here: kind, torque, acceleration, stall_torque"),
    ],
)
def test_new_key_set_by_override_is_caught_by_validation(override, message):
    with pytest.raises(CaseError, match=re.escape(message)):
        load_case(PAPER, [override])


def test_every_schema_key_is_documented():
    def keys(model: type[BaseModel], prefix: str) -> list[str]:
        found = []
        for name, info in model.model_fields.items():
            args = getattr(info.annotation, "__args__", ())
            sub = args[0] if args and isinstance(args[0], type) and issubclass(args[0], BaseModel) else info.annotation
            if isinstance(sub, type) and issubclass(sub, BaseModel):
                found += keys(sub, f"{prefix}{name}.")
            else:
                found.append(prefix + name)
        return found

    reference = (ROOT / "docs" / "case-reference.md").read_text(encoding="utf-8")
    documented = set(re.findall(r"^\| `([a-z_.]+)` \|", reference, flags=re.MULTILINE))
    schema = set(keys(Case, ""))
    assert len(schema) > 50
    assert schema == documented
