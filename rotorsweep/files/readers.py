"""One file-kind check shared by every reader of rotorsweep files (``show``, ``waterfall``, ``plot``),
and the readers of what the figures draw that no other module reads (spin, torques, a boundary).

Every file that rotorsweep writes has a ``kind`` root attribute (``modes``, ``waterfall``,
``boundary``, ``sweep``), except run files, which are recognised by their layout.  A reader opens
its file with :func:`open_result`, which turns every way the file can be wrong into one line.
"""

from __future__ import annotations

import contextlib
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from ..errors import CaseError
from ..rotor.fem import DOFNAMES
from .h5io import as_array, read_string_attr

_SERIES = {"spin/angle": ("time",), "spin/speed": ("time",)}
_RESPONSE = {f"response/{name}": ("time", "node") for name in DOFNAMES}
_CAMPBELL = {f"campbell/{name}": ("speed", "mode") for name in ("frequency", "damping_ratio", "whirl")}
_CRITICALS = {f"critical_speeds/{name}": ("critical",)
              for name in ("speed", "whirl", "damping_ratio", "rest_frequency")}
LAYOUTS: dict[str, dict[str, tuple[str | int, ...]]] = {
    "run": {"time": ("time",), "nodes/z": ("node",), **_SERIES, **_RESPONSE},
    "modes": {"natural_frequencies": ("mode",), "nodes/z": ("node",), "campbell/speed": ("speed",), **_CAMPBELL,
              **_CRITICALS},
    "waterfall": {"speed": ("speed",), "frequency": ("frequency",), "amplitude": ("speed", "frequency")},
    "boundary": {**{name: ("vary",) for name in ("vary", "threshold", "bracket_low", "bracket_high")},
                 "fit/linear": (2,), "fit/cubic": (4,)},
    "response": {"speed": ("speed",), "nodes/z": ("node",), "amplitude": ("speed", "node"),
                 "resistive_torque": ("speed",)},
}
"""The numeric datasets that every file of a kind holds, with their dimensions: a name is a length shared
by every dataset that names it, a number a fixed length.  The ``kind`` root attribute names the kind."""
ROOT_ATTRS = {"run": ("case",), "modes": ("case",), "waterfall": ("case", "node", "dof"),
              "boundary": ("case", "critical", "vary_key", "search_key"), "response": ("case",)}
"""Root attributes that every file of a kind holds."""


class FileKindError(CaseError, ValueError):
    """A file is missing, not HDF5, damaged, or not the kind of rotorsweep file a reader expects."""


def file_kind(f: h5py.File) -> str | None:
    """The ``kind`` root attribute of ``f``; ``run`` for a file with the run layout but no ``kind``; else None."""
    if "kind" in f.attrs:
        return read_string_attr(f, "kind")
    return "run" if all(name in f for name in LAYOUTS["run"]) else None


def _missing_part(f: h5py.File, kind: str, attrs: tuple[str, ...]) -> str | None:
    """What a file that says it is of ``kind`` lacks for a reader that also needs root ``attrs``, or None."""
    for name in ROOT_ATTRS[kind] + attrs:
        if name not in f.attrs:
            return f"no root attribute {name!r}"
    lengths: dict[str | int, int] = {}
    for name, dims in LAYOUTS[kind].items():
        item = f.get(name)
        if not isinstance(item, h5py.Dataset) or item.dtype.kind not in "biuf":
            return f"no numeric dataset {name!r}"
        if len(item.shape) == len(dims):
            for dim, length in zip(dims, item.shape):
                lengths.setdefault(dim, dim if isinstance(dim, int) else length)
        expected = tuple(lengths.get(dim, "?") for dim in dims)
        if item.shape != expected:
            return f"{name!r} has shape {item.shape}, expected {expected} ({', '.join(map(str, dims))})"
    return None


def _describe_kind(kind: str | None) -> str:
    return "an HDF5 file that rotorsweep did not write (no 'kind' attribute)" if kind is None else f"a {kind!r} file"


@contextlib.contextmanager
def open_result(path: str | Path, kind: str, attrs: tuple[str, ...] = ()) -> Iterator[h5py.File]:
    """Open the rotorsweep file ``path`` of ``kind`` (a key of :data:`LAYOUTS`) for reading.

    ``attrs`` are root attributes that this reader needs beyond :data:`ROOT_ATTRS`.
    Raises :class:`FileKindError` (a CaseError: exit 2), in one line naming the file and what was
    expected, when the file is missing, not HDF5, truncated, of another kind or lacks part of its
    layout, including read errors inside the ``with`` body.
    """
    path = Path(path)
    if not path.is_file():
        raise FileKindError(f"{path}: no such file (expected a rotorsweep {kind} file)")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise FileKindError(f"{path}: not a rotorsweep {kind} file: not readable as HDF5 ({exc})") from None
    try:
        found = file_kind(f)
        if found != kind:
            raise FileKindError(f"{path}: not a rotorsweep {kind} file: it is {_describe_kind(found)}")
        missing = _missing_part(f, kind, attrs)
        if missing:
            raise FileKindError(f"{path}: damaged {kind} file: {missing}")
        yield f
    except (OSError, KeyError) as exc:
        raise FileKindError(f"{path}: damaged {kind} file ({exc})") from None
    finally:
        f.close()


def peek_kind(path: str | Path, expected: str) -> str | None:
    """The kind of the file ``path`` (see :func:`file_kind`); FileKindError naming the ``expected`` kinds
    if it cannot be opened."""
    path = Path(path)
    if not path.is_file():
        raise FileKindError(f"{path}: no such file (expected a rotorsweep {expected} file)")
    try:
        with h5py.File(path, "r") as f:
            return file_kind(f)
    except OSError as exc:
        raise FileKindError(f"{path}: not a rotorsweep {expected} file: not readable as HDF5 ({exc})") from None


def require_samples(f: h5py.File, path: str | Path) -> int:
    """The sample count of the open run file ``f``; FileKindError when it has none (interrupted at once)."""
    samples = f["time"].shape[0]
    if samples == 0:
        outcome = read_string_attr(f, "outcome") if "outcome" in f.attrs else "unknown"
        raise FileKindError(f"{path}: the run has no samples to show (outcome {outcome})")
    return samples


TITLE_LIMIT = 120
"""Characters of a case title that the terminal and the figures show."""


def shorten(text: str, limit: int = TITLE_LIMIT) -> str:
    """``text`` on one line, cut to ``limit`` characters with an ellipsis."""
    line = " ".join(text.split())
    return line if len(line) <= limit else line[: limit - 1] + "…"


def case_title(case: str) -> str:
    """The shortened ``title`` of a case TOML; empty when it has none or is not TOML."""
    try:
        title = tomllib.loads(case).get("title", "")
    except tomllib.TOMLDecodeError:
        return ""
    return shorten(title) if isinstance(title, str) else ""


def read_case(path: str | Path, kind: str) -> str:
    """The case TOML of the rotorsweep file ``path`` of ``kind``; FileKindError if it is not TOML."""
    with open_result(path, kind) as f:
        case = read_string_attr(f, "case")
    try:
        tomllib.loads(case)
    except tomllib.TOMLDecodeError:
        raise FileKindError(f"{path}: damaged {kind} file: its 'case' attribute is not TOML") from None
    return case


# --- what the figures draw ---------------------------------------------------------------------


@dataclass(frozen=True)
class SpinHistory:
    """A run's spin against time and the critical speeds it met (SI units), with its case TOML."""

    case: str
    source: str  # the run file
    time: np.ndarray  # (time,) s
    angle: np.ndarray  # (time,) rad
    speed: np.ndarray  # (time,) rad/s
    criticals: np.ndarray  # critical speeds, rad/s: those the verdict judged, else all the run file lists
    captured_index: int  # the critical that captured the run, 0 if none
    captured_speed: float  # rad/s, NaN if not captured


def read_spin(path: str | Path) -> SpinHistory:
    """The spin history of the run file ``path``; FileKindError if it has none."""
    case = read_case(path, "run")
    with open_result(path, "run") as f:
        require_samples(f, path)
        time, angle, speed = (as_array(f[name]) for name in ("time", "spin/angle", "spin/speed"))
        judged = as_array(f["verdict/critical_speed"]) if "verdict" in f else np.empty(0)
        listed = "judged" if "critical_speeds/judged" in f else "forward"  # files before the judged list: forward
        criticals = judged if judged.size else as_array(f[f"critical_speeds/{listed}"])
        captured = int(f["verdict"].attrs["captured_index"]) if "verdict" in f else 0
        at = float(f["verdict"].attrs["captured_speed"]) if captured else np.nan
    return SpinHistory(case, str(path), time, angle, speed, criticals, captured, at)


@dataclass(frozen=True)
class TorqueHistory:
    """A run's drive and load torques (N m) against its spin speed (rad/s), with its case TOML."""

    case: str
    speed: np.ndarray  # (time,) rad/s
    drive: np.ndarray  # (time,) N m
    load: np.ndarray  # (time,) N m
    limited: np.ndarray | None  # (time,) bool: a controlled drive at its torque limit; None for other drives
    criticals: np.ndarray  # the judged critical speeds, rad/s (one per passage)


def read_torques(path: str | Path) -> TorqueHistory:
    """The torques of the run file ``path``; CaseError if it records none (written before rotorsweep 0.2)."""
    case = read_case(path, "run")
    with open_result(path, "run") as f:
        require_samples(f, path)
        if "spin/drive_torque" not in f:
            raise CaseError(f"{path}: this run file records no torques (written before rotorsweep 0.2)")
        speed, drive, load = (as_array(f[name]) for name in ("spin/speed", "spin/drive_torque", "spin/load_torque"))
        limited = as_array(f["spin/torque_limited"]).astype(bool) if "spin/torque_limited" in f else None
        judged = as_array(f["verdict/critical_speed"]) if "verdict" in f else np.empty(0)
    return TorqueHistory(case, speed, drive, load, limited, judged)


@dataclass(frozen=True)
class BoundaryTable:
    """A boundary study's thresholds against the varied key, their brackets and fits, with its case TOML."""

    case: str
    critical: int
    vary_key: str
    search_key: str
    vary_unit: str
    threshold_unit: str
    vary: np.ndarray  # (vary,) vary_unit
    threshold: np.ndarray  # (vary,) threshold_unit, NaN where the search did not succeed
    bracket_low: np.ndarray  # (vary,) threshold_unit
    bracket_high: np.ndarray  # (vary,) threshold_unit
    linear: np.ndarray  # (2,) fit coefficients, highest power first
    cubic: np.ndarray  # (4,)


def read_boundary(path: str | Path) -> BoundaryTable:
    """The boundary file ``path`` (``rotorsweep boundary``); FileKindError for any other file."""
    case = read_case(path, "boundary")
    with open_result(path, "boundary") as f:
        return BoundaryTable(
            case=case,
            critical=int(f.attrs["critical"]),
            vary_key=read_string_attr(f, "vary_key"),
            search_key=read_string_attr(f, "search_key"),
            vary_unit=read_string_attr(f["vary"], "units"),
            threshold_unit=read_string_attr(f["threshold"], "units"),
            vary=as_array(f["vary"]),
            threshold=as_array(f["threshold"]),
            bracket_low=as_array(f["bracket_low"]),
            bracket_high=as_array(f["bracket_high"]),
            linear=as_array(f["fit/linear"]),
            cubic=as_array(f["fit/cubic"]),
        )
