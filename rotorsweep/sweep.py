"""Parameter studies: a grid (or zip) of case variations, one run file per point, a summary table.

``--vary KEY=V1,V2,...`` takes the key paths of ``--set`` and TOML values.  Every point's case
is resolved and validated before any runs.  A point is the pure function
:func:`run_point` ``(case_toml, output_path) -> row``, so it runs on any worker.  A point whose
file already holds a completed run (stopped, passed, captured or incomplete) of the same resolved case
(equal ``case_hash``) is not run again.  Layout of the files: docs/studies.md.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import itertools
import math
import os
import re
import tomllib
from collections import Counter
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, get_args, get_origin

import h5py
import numpy as np
from pydantic import BaseModel

from .case import Case, apply_overrides, case_from_dict, case_hash, case_to_toml, load_case
from .errors import CaseError
from .executors import ProgressCallback, Runner
from .h5io import atomic_h5, dataset, exclusive, string_attr
from .results import RunFile, read_run
from .runup import run_case

COMPLETED = ("stopped", "passed", "captured", "slow", "incomplete")
NOT_STARTED = "interrupted before its run-up started"
STUDY_LOCK = "rotorsweep.lock"  # in a study's directory, held while a sweep or boundary writes there
SEPARATOR = "__"  # between the KEY=VALUE parts of a point's file name
_UNSAFE = re.compile(r"[^A-Za-z0-9._=+,-]")
_MAX_STEM = 200  # characters; longer names end in a hash of the full name


# --- keys and values ---------------------------------------------------------------------------


def _table_of(annotation: Any) -> type[BaseModel] | None:
    """The model of a table or array-of-tables field, else None."""
    if get_origin(annotation) is tuple:
        annotation = get_args(annotation)[0]
    return annotation if isinstance(annotation, type) and issubclass(annotation, BaseModel) else None


def key_unit(key: str) -> str:
    """The SI unit of the case key ``key`` (a ``--set`` path) from the schema; ``"1"`` if it has none."""
    model: type[BaseModel] | None = Case
    info = None
    for segment in key.split("."):
        if segment.isdigit() and info is not None and get_origin(info.annotation) is tuple:
            continue
        if model is None or segment not in model.model_fields:
            raise CaseError(f"unknown key '{key}'")
        info = model.model_fields[segment]
        model = _table_of(info.annotation)
    return (info.json_schema_extra or {}).get("unit", "1")


def column_name(name: str, unit: str | None) -> str:
    """``name`` with its unit as a suffix: ``final_speed`` in rad/s is ``final_speed_rad_s``."""
    if unit in (None, "", "1"):
        return name
    return f"{name}_{unit.replace('^', '').replace(' ', '_').replace('/', '_')}"


def value_text(value: Any) -> str:
    """A short canonical text of a TOML value, for file names and tables."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(map(value_text, value)) + "]"
    if isinstance(value, Mapping):
        return "{" + ",".join(f"{k}={value_text(v)}" for k, v in value.items()) + "}"
    return str(value)


def is_number(value: Any) -> bool:
    """Whether a TOML value is an integer or a float (not a boolean)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def value_at(data: Mapping[str, Any], key: str) -> Any:
    """The value at the dotted ``key`` of raw case data (0-based integer segments index arrays)."""
    node: Any = data
    for segment in key.split("."):
        node = node[int(segment)] if isinstance(node, list) else node[segment]
    return node


def file_stem(assignments: Sequence[tuple[str, Any]]) -> str:
    """Filesystem-safe file name (without ``.h5``) of a point: ``unbalance.0.mass=0.006``."""
    full = SEPARATOR.join(f"{key}={value_text(value)}" for key, value in assignments)
    stem = _UNSAFE.sub("_", full)
    if len(stem) > _MAX_STEM:
        stem = stem[: _MAX_STEM - 17] + "-" + hashlib.sha256(full.encode()).hexdigest()[:16]
    return stem


# --- parsing --vary ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Variation:
    """One ``--vary KEY=V1,V2,...``: the key path and the TOML text of each value."""

    key: str
    texts: tuple[str, ...]


def split_values(text: str) -> list[str]:
    """Split ``V1,V2,...`` at the commas outside TOML strings, arrays and inline tables."""
    items, start, depth, quote, escaped = [], 0, 0, "", False
    for i, ch in enumerate(text):
        if quote:
            if escaped:
                escaped = False
            elif ch == "\\" and quote == '"':
                escaped = True
            elif ch == quote:
                quote = ""
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            items.append(text[start:i].strip())
            start = i + 1
    items.append(text[start:].strip())
    return items


def parse_vary(text: str) -> Variation:
    """Parse ``KEY=V1,V2,...``; a missing key, ``=`` or value raises CaseError."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key or not all(s.strip() for s in key.split(".")):
        raise CaseError(f"--vary {text!r}: expected KEY=V1,V2,... with a dotted KEY, e.g. unbalance.0.mass=1e-3,6e-3")
    texts = split_values(raw)
    if not all(texts):
        raise CaseError(f"--vary {text!r}: empty value; separate the values of {key} with single commas")
    return Variation(key, tuple(texts))


def assignments(variations: Sequence[Variation], zipped: bool) -> list[tuple[tuple[str, str], ...]]:
    """Every point's ``(key, text)`` pairs: the grid (last key fastest), or the values taken in step."""
    keys = [v.key for v in variations]
    repeated = sorted(k for k, n in Counter(keys).items() if n > 1)
    if repeated:
        raise CaseError(f"--vary {repeated[0]} is given more than once; list all its values in one --vary")
    columns = [v.texts for v in variations]
    if zipped:
        if len({len(c) for c in columns}) > 1:
            counts = ", ".join(f"{v.key} has {len(v.texts)}" for v in variations)
            raise CaseError(f"--zip needs the same number of values for every --vary key: {counts}")
        combos = zip(*columns, strict=True)
    else:
        combos = itertools.product(*columns)
    return [tuple(zip(keys, combo, strict=True)) for combo in combos]


# --- points ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Point:
    """One resolved case of a study, the values it was given, and its file name."""

    values: tuple[tuple[str, Any], ...]  # (key, value as parsed from TOML)
    case: Case
    file: str


def resolve_point(base: Mapping[str, Any], pairs: Sequence[tuple[str, str]]) -> Point:
    """Apply ``(key, TOML text)`` pairs to the raw base case and validate; problems raise CaseError."""
    overrides = [f"{key}={text}" for key, text in pairs]
    try:
        data = apply_overrides(base, overrides)
        case = case_from_dict(data)
        case.require_drive()
    except CaseError as exc:
        message = str(exc)
        for override in overrides:
            message = message.removeprefix(f"--set {override}: ")
        raise CaseError(f"point {', '.join(overrides)}: {message}") from None
    values = tuple((key, value_at(data, key)) for key, _ in pairs)
    return Point(values, case, file_stem(values) + ".h5")


def unique_files(points: Sequence[Point]) -> None:
    """Raise CaseError if two points would write the same file."""
    seen: dict[str, Point] = {}
    for point in points:
        if point.file in seen:
            first, second = (", ".join(f"{k}={value_text(v)}" for k, v in p.values) for p in (seen[point.file], point))
            raise CaseError(f"points {first} and {second} would share the file {point.file}: give distinct values")
        seen[point.file] = point


def read_base(path: str | Path, overrides: Sequence[str]) -> tuple[Case, dict[str, Any]]:
    """The validated base case and its raw data (``--set`` applied), to which points add their values."""
    base = load_case(path, overrides)
    return base, apply_overrides(tomllib.loads(Path(path).read_text(encoding="utf-8")), overrides)


@dataclass(frozen=True)
class Study:
    """A validated sweep: the base case, the varied keys and every point."""

    base: Case
    keys: tuple[str, ...]
    zipped: bool
    points: tuple[Point, ...]


def build_study(path: str | Path, vary: Sequence[str], zipped: bool = False, overrides: Sequence[str] = ()) -> Study:
    """Read the base case, parse every ``--vary`` and resolve and validate every point."""
    if not vary:
        raise CaseError("give at least one --vary KEY=V1,V2,...")
    base, data = read_base(path, overrides)
    variations = [parse_vary(text) for text in vary]
    points = tuple(resolve_point(data, pairs) for pairs in assignments(variations, zipped))
    unique_files(points)
    return Study(base, tuple(v.key for v in variations), zipped, points)


# --- running points and reading their rows -----------------------------------------------------

Row = dict[str, Any]


def empty_row(outcome: str, message: str = "") -> Row:
    """A row without figures: a point that failed before writing its file, or has not run yet."""
    return {
        "outcome": outcome,
        "message": message,
        "final_speed": math.nan,
        "captured_index": 0,
        "captured_speed": math.nan,
        "index": [],
        "direction": [],
        "critical_speed": [],
        "passed": [],
        "peak_amplitude": [],
        "peak_bearing_load": [],
        "wall_time": math.nan,
        "file": "",
    }


def row_from_run(run: RunFile) -> Row:
    """A summary row (SI units) from a run file: outcome, speeds, per-critical speeds and peaks."""
    row = empty_row(run.outcome, run.message) | {"wall_time": float(run.attrs["wall_time"]), "file": run.path.name}
    v = run.verdict
    if v is not None:
        row |= {
            "final_speed": v.final_speed,
            "captured_index": v.captured_index or 0,
            "captured_speed": math.nan if v.captured_speed is None else v.captured_speed,
            "index": [int(i) for i in v.index],
            "direction": [int(d) for d in v.direction],
            "critical_speed": [float(s) for s in v.criticals],
            "passed": [bool(p) for p in v.passed],
            "peak_amplitude": [float(a) for a in v.peak_amplitude],
            "peak_bearing_load": [float(f) for f in v.peak_bearing_load],
        }
    return row


def run_point(case_toml: str, output: str) -> Row:
    """Run one point's case (TOML) into ``output`` and return its summary row; never raises."""
    try:
        run_case(case_from_dict(tomllib.loads(case_toml)), output)
        return row_from_run(read_run(output))
    except KeyboardInterrupt:
        return interrupted_row(Path(output))
    except Exception as exc:
        return empty_row("failed", f"{type(exc).__name__}: {exc}")


def interrupted_row(path: Path) -> Row:
    """The row of a point stopped by an interrupt: its file's, if the run had started writing one."""
    with contextlib.suppress(OSError, KeyError, ValueError):
        run = read_run(path)
        if run.outcome == "interrupted":
            return row_from_run(run)
    return empty_row("interrupted", NOT_STARTED)


def completed_row(path: Path, case: Case) -> Row | None:
    """The row of ``path`` if it holds a completed run of exactly ``case``, else None (run it again)."""
    if not path.is_file():
        return None
    try:
        run = read_run(path)
    except (OSError, KeyError, ValueError):
        return None
    if run.outcome not in COMPLETED or run.attrs.get("case_hash") != case_hash(case):
        return None
    return row_from_run(run)


# --- the summary table -------------------------------------------------------------------------


@dataclass(frozen=True)
class Column:
    """One column of a table: name (unit suffixed), values, and the unit (None for text)."""

    name: str
    values: list
    units: str | None


def _per_critical(rows: Sequence[Row], field: str, name: str, units: str) -> list[Column]:
    """One column per passage (a forward critical speed, numbered as in the run files, met going up, or
    going down: ``_down``) that any row judged."""
    passages = sorted({p for row in rows for p in zip(row["index"], row["direction"], strict=True)},
                      key=lambda p: (-p[1], p[0]))
    columns = []
    for k, direction in passages:
        values = [dict(zip(zip(row["index"], row["direction"]), row[field], strict=True)).get((k, direction), math.nan)
                  for row in rows]
        label = f"{name}_{k}" if direction > 0 else f"{name}_{k}_down"
        columns.append(Column(column_name(label, units), values, units))
    return columns


def value_columns(keys: Sequence[str], values: Sequence[Sequence[Any]]) -> list[Column]:
    """The varied keys' columns: numbers in the key's unit, anything else as TOML text."""
    columns = []
    for j, key in enumerate(keys):
        cells = [v[j] for v in values]
        if all(is_number(c) for c in cells):
            unit = key_unit(key)
            columns.append(Column(column_name(key, unit), [float(c) for c in cells], unit))
        else:
            columns.append(Column(key, [value_text(c) for c in cells], None))
    return columns


def summary_columns(study: Study, rows: Sequence[Row]) -> list[Column]:
    """The summary table: one row per point, SI units in the column names."""
    return [
        Column("point", list(range(len(rows))), "1"),
        *value_columns(study.keys, [[v for _, v in p.values] for p in study.points]),
        Column("outcome", [r["outcome"] for r in rows], None),
        Column("final_speed_rad_s", [r["final_speed"] for r in rows], "rad/s"),
        Column("captured_index", [r["captured_index"] for r in rows], "1"),
        Column("captured_speed_rad_s", [r["captured_speed"] for r in rows], "rad/s"),
        *_per_critical(rows, "critical_speed", "critical", "rad/s"),
        *_per_critical(rows, "peak_amplitude", "peak", "m"),
        *_per_critical(rows, "peak_bearing_load", "bearing_load", "N"),
        Column("wall_time_s", [r["wall_time"] for r in rows], "s"),
        Column("file", [r["file"] for r in rows], None),
        Column("message", [r["message"] for r in rows], None),
    ]


def _cell(value: Any) -> str:
    """A CSV cell: floats in full precision, NaN as an empty cell."""
    if isinstance(value, float):
        return repr(float(value)) if math.isfinite(value) else ""
    return str(value)


def write_csv(path: Path, columns: Sequence[Column], comments: Sequence[str] = ()) -> None:
    """Write ``columns`` as CSV (empty cell for NaN) after ``# comment`` lines, atomically."""
    part = path.with_name(path.name + ".part")
    try:
        with part.open("w", newline="", encoding="utf-8") as f:
            for line in comments:
                f.write(f"# {line}\n")
            writer = csv.writer(f)
            writer.writerow([c.name for c in columns])
            writer.writerows(zip(*([_cell(v) for v in c.values] for c in columns), strict=True))
    except BaseException:
        part.unlink(missing_ok=True)
        raise
    os.replace(part, path)


def put_column(group: h5py.Group, column: Column, dim: str) -> None:
    """Store a column along dimension ``dim``: numbers with their units, text as UTF-8 strings."""
    if column.units is None:
        ds = group.create_dataset(column.name, data=column.values, dtype=h5py.string_dtype("utf-8"))
        ds.dims[0].attach_scale(group[dim])
    else:
        dataset(group, column.name, np.asarray(column.values), column.units, (dim,))


def write_summary(directory: Path, study: Study, rows: Sequence[Row]) -> None:
    """Rewrite ``summary.csv`` and ``summary.h5`` (netCDF: dimension ``point``) in ``directory``."""
    columns = summary_columns(study, rows)
    write_csv(directory / "summary.csv", columns)
    with atomic_h5(directory / "summary.h5") as f:
        string_attr(f, "kind", "sweep")
        string_attr(f, "case", case_to_toml(study.base))
        f.attrs.create("vary", list(study.keys), dtype=h5py.string_dtype("utf-8"))
        string_attr(f, "mode", "zip" if study.zipped else "grid")
        for column in columns:  # "point" first: the dimension scale the others attach to
            put_column(f, column, "point")


# --- running a study ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepResult:
    """Every point's row, how many were reused from an earlier run, and where the files are."""

    directory: Path
    rows: tuple[Row, ...]
    reused: int

    def count(self, outcome: str) -> int:
        """Number of points with ``outcome``."""
        return sum(row["outcome"] == outcome for row in self.rows)


@contextlib.contextmanager
def study_directory(directory: str | Path) -> Iterator[Path]:
    """Create ``directory`` and hold its study lock: OutputError if another sweep or boundary writes there."""
    directory = Path(directory).resolve()
    directory.mkdir(parents=True, exist_ok=True)
    with exclusive(directory / STUDY_LOCK, directory):
        yield directory


def run_sweep(
    study: Study, directory: str | Path, runner: Runner, progress: ProgressCallback | None = None
) -> SweepResult:
    """Run every point not already done in ``directory``, rewriting the summary as each finishes.

    On an interrupt the running points end (their rows are kept), the points not run are
    marked ``interrupted`` in the summary, and KeyboardInterrupt is raised again.
    """
    with study_directory(directory) as directory:
        return _sweep(study, directory, runner, progress)


def _sweep(study: Study, directory: Path, runner: Runner, progress: ProgressCallback | None) -> SweepResult:
    rows = [completed_row(directory / p.file, p.case) for p in study.points]
    reused = sum(row is not None for row in rows)
    for i, point in enumerate(study.points):
        if rows[i] is None:
            runner.submit(i, run_point, case_to_toml(point.case), str(directory / point.file))
    current = [row or empty_row("pending") for row in rows]
    write_summary(directory, study, current)
    done = reused
    if progress is not None:
        progress(done, len(current))
    try:
        for i, row, error in runner.completed():
            current[i] = row if error is None else empty_row("failed", error)
            write_summary(directory, study, current)
            done += 1
            if progress is not None:
                progress(done, len(current))
    except KeyboardInterrupt:
        for i, row, error in runner.stop():
            current[i] = row if error is None else empty_row("failed", error)
        current = [empty_row("interrupted", NOT_STARTED) if r["outcome"] == "pending" else r for r in current]
        write_summary(directory, study, current)
        raise
    return SweepResult(directory, tuple(current), reused)


def describe(result: SweepResult) -> str:
    """One line: points by outcome, how many ran and how many were reused, and the summary files."""
    counts = Counter(row["outcome"] for row in result.rows)
    outcomes = ", ".join(f"{n} {outcome}" for outcome, n in sorted(counts.items()))
    ran = len(result.rows) - result.reused
    summary = result.directory / "summary"
    files = f"wrote {summary}.csv and {summary}.h5"
    return f"{len(result.rows)} points ({outcomes}); ran {ran}, reused {result.reused}; {files}"
