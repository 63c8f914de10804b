"""Case schema: the typed, immutable description of one rotor, its drive and its run.

A case is read from TOML, ``--set KEY=VALUE`` overrides are applied, and the result is
validated into a frozen :class:`Case`. The core reads only :class:`Case` objects, never
raw dictionaries. All quantities are SI (m, kg, s, rad, N, Pa). Node numbers are 1-based
as in the paper; array indices in key paths such as ``unbalance.0.mass`` are 0-based.
Every problem is reported as one :class:`~rotorsweep.errors.CaseError` naming the key.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import tomllib
from collections.abc import Mapping, Sequence
from copy import deepcopy
from pathlib import Path
from types import UnionType
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import annotated_types
import tomli_w
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    Strict,
    ValidationError,
    model_serializer,
    model_validator,
)
from pydantic.fields import FieldInfo
from pydantic_core import PydanticCustomError

from rotorsweep.errors import CaseError, InputError

Real = Annotated[float, Strict()]
"""A float; integers are accepted, booleans and strings are not. NaN/inf are rejected by the models."""

Int = Annotated[int, Strict()]
"""An integer; booleans and floats are not accepted."""


def _quantity(default: Any = ..., *, unit: str, **bounds: float) -> Any:
    """A model field holding a number in ``unit`` with pydantic bounds (gt, ge, lt)."""
    return Field(default, json_schema_extra={"unit": unit}, **bounds)


def _integer_only(value: Any) -> Any:
    """Reject floats and booleans before a ``Literal`` of integers compares them by value."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise PydanticCustomError("int_type", "Input should be a valid integer")
    return value


class _Frozen(BaseModel):
    """Base of all case models: immutable, unknown keys and NaN/inf rejected."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class Material(_Frozen):
    """Isotropic, linear-elastic shaft material."""

    density: Real = _quantity(unit="kg/m^3", gt=0)
    youngs_modulus: Real = _quantity(unit="Pa", gt=0)


def _check_bore(inner_radius: float, radius: float) -> None:
    """Raise ValueError unless the bore (m) is smaller than the outer radius (m)."""
    if inner_radius >= radius:
        raise ValueError(f"inner_radius = {inner_radius!r} m must be smaller than radius = {radius!r} m")


class ShaftSection(_Frozen):
    """A cylindrical (optionally hollow) length of shaft meshed with equal elements."""

    length: Real = _quantity(unit="m", gt=0)
    radius: Real = _quantity(unit="m", gt=0)
    inner_radius: Real = _quantity(0.0, unit="m", ge=0)
    elements: Int = Field(ge=1)

    @model_validator(mode="after")
    def _hollow(self) -> ShaftSection:
        _check_bore(self.inner_radius, self.radius)
        return self


_UNIFORM_KEYS = ("length", "radius", "inner_radius", "elements")


class Shaft(_Frozen):
    """The shaft: uniform (length, radius, inner_radius, elements) or a list of sections from z = 0."""

    length: Real | None = _quantity(None, unit="m", gt=0)
    radius: Real | None = _quantity(None, unit="m", gt=0)
    inner_radius: Real = _quantity(0.0, unit="m", ge=0)
    elements: Int | None = Field(None, ge=1)
    section: tuple[ShaftSection, ...] = ()

    @model_validator(mode="after")
    def _one_form(self) -> Shaft:
        uniform = [k for k in _UNIFORM_KEYS if k in self.model_fields_set and getattr(self, k) is not None]
        if self.section:
            if uniform:
                raise ValueError(
                    f"give either a uniform shaft ({', '.join(uniform)}) or [[shaft.section]] tables, not both"
                )
            return self
        missing = [k for k in ("length", "radius", "elements") if getattr(self, k) is None]
        if missing:
            raise ValueError(
                f"missing {', '.join(missing)}: a uniform shaft needs length (m), radius (m) and elements; "
                "a stepped or hollow shaft is given as [[shaft.section]] tables instead"
            )
        _check_bore(self.inner_radius, self.radius)
        return self

    @model_serializer(mode="wrap")
    def _dump(self, handler: Any) -> dict[str, Any]:
        data = handler(self)
        data.pop("section" if not self.section else "inner_radius", None)
        return data

    def sections(self) -> tuple[ShaftSection, ...]:
        """The shaft as sections in order from z = 0; a uniform shaft is a single section."""
        if self.section:
            return self.section
        return (
            ShaftSection(
                length=self.length, radius=self.radius, inner_radius=self.inner_radius, elements=self.elements
            ),
        )

    @property
    def total_length(self) -> float:
        """Length of the whole shaft (m)."""
        return math.fsum(s.length for s in self.sections())

    @property
    def total_elements(self) -> int:
        """Number of finite elements of the whole shaft; the nodes are 1..total_elements + 1."""
        return sum(s.elements for s in self.sections())


class Located(_Frozen):
    """A point on the shaft: a 1-based node number or an axial position z (m) from the shaft start."""

    node: Int | None = None
    z: Real | None = _quantity(None, unit="m")

    @model_validator(mode="after")
    def _one_location(self) -> Located:
        if self.node is not None and self.z is not None:
            raise ValueError("give node or z, not both")
        if self.node is None and self.z is None:
            raise ValueError("give its location as node (1-based node number) or z (m from the shaft start)")
        return self


NonNegative = Annotated[float, Strict(), annotated_types.Ge(0)]
"""A float >= 0; integers are accepted, booleans and strings are not."""

BEARING_COEFFICIENTS = ("kxx", "kyy", "kxy", "kyx", "cxx", "cyy", "cxy", "cyx")


class Bearing(Located):
    """Linear bearing: stiffness (N/m) and damping (N s/m) coefficients in the x-y plane.

    Each coefficient is a number, or an array with one value per spin speed of ``speeds`` (rad/s,
    strictly increasing): interpolated linearly in the spin speed between those speeds and held
    at its end values outside them (docs/model.md, sect. 12).  Numbers and arrays can be mixed.
    """

    kxx: NonNegative | tuple[NonNegative, ...] = _quantity(unit="N/m")
    kyy: NonNegative | tuple[NonNegative, ...] = _quantity(unit="N/m")
    kxy: Real | tuple[Real, ...] = _quantity(0.0, unit="N/m")
    kyx: Real | tuple[Real, ...] = _quantity(0.0, unit="N/m")
    cxx: NonNegative | tuple[NonNegative, ...] = _quantity(0.0, unit="N s/m")
    cyy: NonNegative | tuple[NonNegative, ...] = _quantity(0.0, unit="N s/m")
    cxy: Real | tuple[Real, ...] = _quantity(0.0, unit="N s/m")
    cyx: Real | tuple[Real, ...] = _quantity(0.0, unit="N s/m")
    speeds: tuple[Real, ...] | None = _quantity(None, unit="rad/s")

    @model_validator(mode="after")
    def _tables_match_speeds(self) -> Bearing:
        tables = [k for k in BEARING_COEFFICIENTS if isinstance(getattr(self, k), tuple)]
        if self.speeds is None:
            if tables:
                raise ValueError(f"{tables[0]} is an array: give speeds (rad/s), one spin speed per value")
            return self
        speeds = self.speeds
        if len(speeds) < 2:
            raise ValueError(f"speeds has {len(speeds)} point(s): a coefficient table needs at least 2")
        steps = [b - a for a, b in zip(speeds, speeds[1:])]
        if min(steps) <= 0:
            raise ValueError(f"speeds must be strictly increasing (rad/s): {list(speeds)!r}")
        if not tables:
            raise ValueError("speeds is given but no coefficient is an array: give one value per speed, or drop speeds")
        for key in tables:
            if len(getattr(self, key)) != len(speeds):
                raise ValueError(f"{key} has {len(getattr(self, key))} values for {len(speeds)} speeds: give one each")
        return self


class Disk(Located):
    """Rigid disk attached to the shaft."""

    mass: Real = _quantity(unit="kg", gt=0)
    polar_inertia: Real = _quantity(unit="kg m^2", ge=0)
    diametral_inertia: Real = _quantity(unit="kg m^2", ge=0)


class Unbalance(Located):
    """Point unbalance: a mass at a radius (eccentricity) and an angle from the x axis at zero spin angle."""

    mass: Real = _quantity(unit="kg", gt=0)
    eccentricity: Real = _quantity(unit="m", gt=0)
    angle: Real = _quantity(0.0, unit="rad")


_DRIVE_TAKES = {
    "torque": ("torque", "acceleration"),
    "speed": ("acceleration",),
    "motor": ("stall_torque", "no_load_speed"),
    "induction": ("synchronous_speed", "breakdown_torque", "breakdown_slip"),
    "curve": ("speeds", "torques"),
    "controlled": ("acceleration", "target_speed", "torque_limit", "speed_bandwidth"),
}
"""The kind-specific keys each drive kind takes."""
_DRIVE_NEEDS = {
    "motor": ("stall_torque", "no_load_speed"),
    "induction": ("synchronous_speed", "breakdown_torque", "breakdown_slip"),
    "curve": ("speeds", "torques"),
    "controlled": ("acceleration", "target_speed", "torque_limit"),
}
"""The kind-specific keys each drive kind needs."""
_DRIVE_OPTIONAL = tuple(dict.fromkeys(key for keys in _DRIVE_TAKES.values() for key in keys))
_TORQUE_PRODUCING = ("torque", "motor", "induction", "curve")
"""The kinds whose torque ``drive.ramp_time`` scales."""


class Drive(_Frozen):
    """What spins the rotor (docs/model.md, sect. 7).

    ``torque``: constant drive torque (N m), or a torque given as the initial angular acceleration
    (rad/s^2) times the spin inertia; the spin is an unknown.
    ``speed``: prescribed spin with constant ``acceleration`` (rad/s^2, 0 = constant speed).
    ``motor``: torque falling linearly from ``stall_torque`` at rest to 0 at ``no_load_speed``.
    ``induction``: the Kloss curve of an induction motor.
    ``curve``: a tabulated torque-speed curve.
    ``controlled``: a speed-controlled drive following a ramp within a torque limit.
    """

    kind: Literal["torque", "speed", "motor", "induction", "curve", "controlled"] = "torque"
    torque: Real | None = _quantity(None, unit="N m")
    acceleration: Real | None = _quantity(None, unit="rad/s^2")
    stall_torque: Real | None = _quantity(None, unit="N m", gt=0)
    no_load_speed: Real | None = _quantity(None, unit="rad/s", gt=0)
    synchronous_speed: Real | None = _quantity(None, unit="rad/s", gt=0)
    breakdown_torque: Real | None = _quantity(None, unit="N m", gt=0)
    breakdown_slip: Real | None = _quantity(None, unit="1", gt=0, le=1)
    speeds: tuple[Real, ...] | None = _quantity(None, unit="rad/s")
    torques: tuple[Real, ...] | None = _quantity(None, unit="N m")
    target_speed: Real | None = _quantity(None, unit="rad/s", gt=0)
    torque_limit: Real | None = _quantity(None, unit="N m", gt=0)
    speed_bandwidth: Real | None = _quantity(None, unit="rad/s", gt=0)
    initial_speed: Real = _quantity(0.0, unit="rad/s", ge=0)
    inertia: Real = _quantity(0.0, unit="kg m^2", ge=0)
    ramp_time: Real = _quantity(0.0, unit="s", ge=0)
    trip_time: Real | None = _quantity(None, unit="s", gt=0)
    load_torque: Real = _quantity(0.0, unit="N m", ge=0)
    load_viscous: Real = _quantity(0.0, unit="N m s/rad", ge=0)
    load_quadratic: Real = _quantity(0.0, unit="N m s^2/rad^2", ge=0)

    @model_validator(mode="before")
    @classmethod
    def _constant_speed_by_default(cls, data: Any) -> Any:
        if isinstance(data, Mapping) and data.get("kind") == "speed" and data.get("acceleration") is None:
            return {**data, "acceleration": 0.0}
        return data

    @model_validator(mode="after")
    def _keys_match_kind(self) -> Drive:
        takes = _DRIVE_TAKES[self.kind]
        for key in _DRIVE_OPTIONAL:
            if getattr(self, key) is not None and key not in takes:
                raise ValueError(
                    f'drive.{key} is not used with drive.kind = "{self.kind}", which takes {", ".join(takes)}'
                )
        if self.kind == "torque" and self.torque is not None and self.acceleration is not None:
            raise ValueError("give drive.torque (N m) or drive.acceleration (rad/s^2), not both")
        missing = [k for k in _DRIVE_NEEDS.get(self.kind, ()) if getattr(self, k) is None]
        if missing:
            raise ValueError(f'drive.kind = "{self.kind}" needs {" and ".join("drive." + k for k in missing)}')
        if self.ramp_time > 0 and self.kind not in _TORQUE_PRODUCING:
            raise ValueError(
                f'drive.ramp_time scales the torque of kinds {", ".join(_TORQUE_PRODUCING)}, not "{self.kind}"'
                + (" (its ramp is drive.acceleration)" if self.kind == "controlled" else "")
            )
        if self.kind == "curve":
            _check_curve(self.speeds, self.torques)
        if self.kind == "controlled" and self.acceleration <= 0:
            raise ValueError(f"drive.acceleration = {self.acceleration!r} rad/s^2 must be > 0 for a controlled drive")
        return self


def _check_curve(speeds: tuple[float, ...], torques: tuple[float, ...]) -> None:
    """Raise ValueError unless ``speeds`` (rad/s) start at 0 and increase strictly, one torque (N m) each."""
    if len(speeds) < 2:
        raise ValueError(f"drive.speeds has {len(speeds)} point(s): a torque curve needs at least 2")
    if len(torques) != len(speeds):
        raise ValueError(f"drive.torques has {len(torques)} values for {len(speeds)} drive.speeds: give one each")
    if speeds[0] != 0:
        raise ValueError(f"drive.speeds must start at 0 rad/s, not {speeds[0]!r}")
    steps = [b - a for a, b in zip(speeds, speeds[1:])]
    if min(steps) <= 0:
        raise ValueError(f"drive.speeds must be strictly increasing (rad/s): {list(speeds)!r}")


class Model(_Frozen):
    """Structural model options."""

    order: Annotated[Literal[2, 4], BeforeValidator(_integer_only)] = 4
    gravity: tuple[Real, Real] | None = _quantity(None, unit="m/s^2")
    axial: Literal["local", "immovable", "free"] = "local"
    """How the centre line is held axially, which sets the order-4 stretching (docs/model.md, sect. 10):
    ``local`` (w = 0 everywhere, the paper), ``immovable`` (ends held at the outermost bearings, w condensed),
    ``free`` (a floating bearing: no stretching)."""


class Run(_Frozen):
    """Time integration of the run-up."""

    duration: Real = _quantity(10.0, unit="s", gt=0)
    output_rate: Real = _quantity(2000.0, unit="samples/s", gt=0)
    rtol: Real = _quantity(1e-6, unit="1", gt=0, lt=0.1)
    atol: Real = _quantity(1e-7, unit="m", gt=0)
    method: Literal["auto", "modal", "full"] = "auto"
    integrator: Literal["auto", "DOP853", "RK45", "Radau", "BDF", "LSODA"] = "auto"
    cutoff_ratio: Real = _quantity(1.5, unit="1", gt=1)
    completeness_tolerance: Real = _quantity(0.01, unit="1", gt=0)
    chunk: Real = _quantity(1.0, unit="s", gt=0)


class Modes(_Frozen):
    """Campbell diagram: modes of the linearised rotor on a grid of spin speeds."""

    max_speed: Real = _quantity(3000.0, unit="rad/s", gt=0)
    speeds: Int = Field(61, ge=2)
    count: Int = Field(8, ge=1)


class Verdict(_Frozen):
    """Thresholds for judging whether the run-up passed or was captured at a critical speed."""

    band: Real = _quantity(0.15, unit="1", gt=0, lt=1)
    capture_fraction: Real = _quantity(0.1, unit="1", gt=0, lt=1)
    capture_revolutions: Real = _quantity(20.0, unit="rev", gt=0)


class Response(_Frozen):
    """Steady 1X unbalance response (``rotorsweep response``) on a grid of spin speeds.

    The grid is ``points`` equal steps up to ``max_speed`` (``modes.max_speed`` when not given),
    or the explicit ``speeds``; either way it is refined around every forward critical speed.
    ``nonlinear`` also traces the steady whirls of the order-4 model through each critical speed.
    """

    max_speed: Real | None = _quantity(None, unit="rad/s", gt=0)
    points: Int = Field(600, ge=2)
    speeds: tuple[Real, ...] | None = _quantity(None, unit="rad/s")
    operating_speed: Real | None = _quantity(None, unit="rad/s", gt=0)
    nonlinear: Annotated[bool, Strict()] = False

    @model_validator(mode="after")
    def _one_grid(self) -> Response:
        if self.speeds is not None and self.max_speed is not None:
            raise ValueError("give response.speeds (rad/s) or response.max_speed (rad/s), not both")
        if self.speeds is not None and not self.speeds:
            raise ValueError("response.speeds must list at least one spin speed > 0 (rad/s)")
        for index, speed in enumerate(self.speeds or ()):
            if not speed > 0:
                raise ValueError(f"response.speeds.{index} = {speed!r} is not allowed: expected a speed > 0 (rad/s)")
        return self


_Z_SLACK = 1e-9
"""Relative tolerance on z at the shaft ends, so z = 1.2 m is on a shaft of sections 0.4 m + 0.8 m."""


def _check_location(path: str, item: Located, shaft: Shaft) -> None:
    """Raise ValueError if ``item`` (at key ``path``) is not on the shaft."""
    if item.node is not None:
        n = shaft.total_elements
        if not 1 <= item.node <= n + 1:
            raise ValueError(f"{path}.node = {item.node} is outside 1..{n + 1} (the shaft has {n} elements)")
    else:
        length = shaft.total_length
        slack = _Z_SLACK * length
        if not -slack <= item.z <= length + slack:
            raise ValueError(f"{path}.z = {item.z!r} m is outside 0..{length!r} m (the shaft's length)")


class Case(_Frozen):
    """One rotor, its drive, and the settings of the runs made on it."""

    title: Annotated[str, Strict()] = ""
    material: Material
    shaft: Shaft
    bearing: tuple[Bearing, ...] = Field(min_length=1)
    disk: tuple[Disk, ...] = ()
    unbalance: tuple[Unbalance, ...] = ()
    drive: Drive = Drive()
    model: Model = Model()
    run: Run = Run()
    modes: Modes = Modes()
    verdict: Verdict = Verdict()
    response: Response = Response()

    @model_validator(mode="after")
    def _located_on_shaft(self) -> Case:
        for name in ("bearing", "disk", "unbalance"):
            for index, item in enumerate(getattr(self, name)):
                _check_location(f"{name}.{index}", item, self.shaft)
        return self

    def require_drive(self) -> Drive:
        """The drive, which must give a torque or an acceleration when its kind is "torque"."""
        drive = self.drive
        if drive.kind == "torque" and drive.torque is None and drive.acceleration is None:
            raise CaseError("drive: give drive.torque (N m) or drive.acceleration (rad/s^2)")
        return drive


# --- error messages -------------------------------------------------------------------------


def _show(value: Any, limit: int = 60) -> str:
    """A value as it would be written in TOML, shortened to ``limit`` characters."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, str):
        text = json.dumps(value, ensure_ascii=False)
    elif isinstance(value, Mapping):
        text = "{" + ", ".join(f"{k} = {_show(v, limit)}" for k, v in value.items()) + "}"
    elif isinstance(value, (list, tuple)):
        text = "[" + ", ".join(_show(v, limit) for v in value) + "]"
    else:
        text = str(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _submodel(annotation: Any) -> type[BaseModel] | None:
    """The model class of a table field or of an array-of-tables field, else None."""
    if get_origin(annotation) is tuple:
        annotation = get_args(annotation)[0]
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return None


def _field_at(loc: tuple[str | int, ...]) -> tuple[FieldInfo | None, bool]:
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
        model = _submodel(info.annotation)
    return info, item


def _scalar_type(annotation: Any) -> Any:
    """The value type of a scalar field, without ``| None`` and ``Annotated`` metadata."""
    if get_origin(annotation) in (Union, UnionType):
        annotation = next(a for a in get_args(annotation) if a is not type(None))
    if get_origin(annotation) is Annotated:
        annotation = get_args(annotation)[0]
    return annotation


def _number_or_array(annotation: Any) -> list[Any] | None:
    """The metadata of the number of a ``number | tuple[number, ...]`` field (a bearing coefficient), else None."""
    members = get_args(annotation) if get_origin(annotation) in (Union, UnionType) else ()
    if len(members) != 2 or get_origin(members[1]) is not tuple:
        return None
    return list(get_args(members[0])[1:]) if get_origin(members[0]) is Annotated else []


_BOUNDS = (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<="))


def _expected(path: str, info: FieldInfo, item: bool) -> str:
    """What the field at ``path`` accepts, in words, with its range and unit."""
    table = _submodel(info.annotation)
    if table is not None:
        if get_origin(info.annotation) is tuple and not item:
            return f"an array of tables [[{path}]]"
        return f"a table with keys {', '.join(table.model_fields)}"
    unit = (info.json_schema_extra or {}).get("unit", "1")
    either = _number_or_array(info.annotation)
    if either is not None:
        bounds = " and ".join(f"{op} {getattr(m, name)!r}" for m in either for name, op in _BOUNDS if hasattr(m, name))
        number = f"a finite number {bounds}".strip()
        return f"{number} ({unit})" if item else f"{number} ({unit}), or an array of them, one per speeds"
    kind = _scalar_type(info.annotation)
    if get_origin(kind) is Literal:
        choices = [_show(v) for v in get_args(kind)]
        return ", ".join(choices[:-1]) + " or " + choices[-1]
    if kind is str:
        return "a string"
    if get_origin(kind) is tuple:
        return f"a finite number ({unit})" if item else f"an array of finite numbers ({unit})"
    bounds = [f"{op} {getattr(m, name)!r}" for m in info.metadata for name, op in _BOUNDS if hasattr(m, name)]
    text = " ".join(["an integer" if kind is int else "a finite number", " and ".join(bounds)]).strip()
    return text if unit == "1" else f"{text} ({unit})"


def _unknown_key(loc: tuple[str | int, ...]) -> str:
    """Message for a key that the table at ``loc[:-1]`` does not have, with the closest known names."""
    path = ".".join(map(str, loc))
    parent = loc[:-1]
    info, _ = _field_at(parent) if parent else (None, False)
    model = _submodel(info.annotation) if info is not None else Case
    names = list(model.model_fields) if model is not None else []
    close = difflib.get_close_matches(str(loc[-1]), names, n=1)
    if close:
        return f"unknown key '{path}'; did you mean '{close[0]}'?"
    return f"unknown key '{path}'; allowed here: {', '.join(names)}"


def _without_member_tags(loc: tuple[str | int, ...]) -> tuple[str | int, ...]:
    """``loc`` without the names pydantic gives the members of a union (``constrained-float``, ``tuple[...]``)."""
    def member(part: str | int) -> bool:
        return isinstance(part, str) and (part == "float" or part.startswith(("tuple[", "constrained-")))

    return tuple(part for part in loc if not member(part))


def _describe(error: Mapping[str, Any]) -> str:
    """One user-facing line for one pydantic error."""
    loc = _without_member_tags(tuple(error["loc"]))
    path = ".".join(map(str, loc))
    kind = error["type"]
    if kind == "extra_forbidden":
        return _unknown_key(loc)
    if kind == "value_error":
        text = str(error["ctx"]["error"])
        return f"{path}: {text}" if path else text
    if not loc:
        return "a case must be a table of keys and values"
    info, item = _field_at(loc)
    if info is None:
        return f"{path}: {error['msg']}"
    if kind in ("missing", "too_short") and get_origin(info.annotation) is tuple and not item:
        return f"at least one [[{path}]] is required"
    if kind == "missing":
        return f"missing required key '{path}': expected {_expected(path, info, item)}"
    return f"{path} = {_show(error['input'])} is not allowed: expected {_expected(path, info, item)}"


def _first_problem(exc: ValidationError) -> str:
    """The message of the most telling error: unknown keys first (a typo explains a missing key)."""
    errors = exc.errors(include_url=False)
    # a number-or-array field fails on both members; the member of the other kind is the lesser news
    telling = [e for e in errors if e["type"] not in ("float_type", "tuple_type")]
    if not telling:  # neither member took the value: the deepest location is the item that is wrong
        return _describe(max(errors, key=lambda e: len(e["loc"])))
    return _describe(min(telling, key=lambda e: e["type"] != "extra_forbidden"))


# --- overrides ------------------------------------------------------------------------------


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
            raise InputError("overrides", text, f"{here} = {_show(node)} is a value, not a table or an array")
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
            raise InputError("overrides", repr(text), "expected KEY=VALUE with a dotted KEY, e.g. unbalance.0.mass=6e-3")
        _set_path(result, keys, _parse_value(raw.strip()), text)
    return result


# --- loading and writing --------------------------------------------------------------------


def _read_toml(path: Path) -> dict[str, Any]:
    """The TOML document in ``path``; unreadable or malformed files raise CaseError."""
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
        raise CaseError(_first_problem(exc)) from None


def load_case(path: str | Path, overrides: Sequence[str] = ()) -> Case:
    """Read the TOML case file ``path``, apply ``KEY=VALUE`` overrides, and validate it."""
    return case_from_dict(apply_overrides(_read_toml(Path(path)), overrides))


def case_to_dict(case: Case) -> dict[str, Any]:
    """The resolved case as TOML-ready data: every default filled in, unset optional keys left out."""
    return case.model_dump(mode="json", exclude_none=True)


def case_to_toml(case: Case) -> str:
    """The resolved case as a TOML document that :func:`load_case` reads back to an equal case."""
    return tomli_w.dumps(case_to_dict(case))


def case_hash(case: Case) -> str:
    """SHA-256 (hex) of the resolved case's canonical TOML; equal cases have equal hashes."""
    return hashlib.sha256(case_to_toml(case).encode("utf-8")).hexdigest()
