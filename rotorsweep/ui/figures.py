"""The figure of each kind of ``rotorsweep plot`` from files: which reader reads them, which plot draws.

:func:`plot_files` checks the kind, the options it takes and the number of files, reads each file
with its reader and hands the result to the ``plot_*`` function of :mod:`rotorsweep.ui.plots`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..errors import CaseError, InputError
from ..files.modes_io import read_modes
from ..files.readers import peek_kind, read_boundary, read_case, read_spin, read_torques
from ..simulation.waterfall import read_history, read_waterfall, waterfall_from_run, waterfall_source
from .plots import (
    NothingToPlot,
    plot_bode,
    plot_boundary,
    plot_campbell,
    plot_modes,
    plot_orbit,
    plot_polar,
    plot_sommerfeld,
    plot_spin,
    plot_time,
    plot_torque,
    plot_waterfall,
    title_of,
)

Files = str | Path | Sequence[str | Path]


def _time(paths: list[Path], node: int = 1, dof: str = "u", envelope: bool = False, window: tuple | None = None):
    return plot_time([read_history(p, node, dof) for p in paths], envelope, window)


def _spin(paths: list[Path], rpm: bool = False, window: tuple | None = None):
    return plot_spin([read_spin(p) for p in paths], rpm, window)


def _orbit(paths: list[Path], node: int = 1, window: tuple | None = None):
    return plot_orbit([read_history(p, node, "whirl") for p in paths], window)


def _campbell(path: Path, rpm: bool = False):
    return plot_campbell(read_modes(path), rpm, title_of(read_case(path, "modes")))


def _modes(path: Path):
    return plot_modes(read_modes(path), title_of(read_case(path, "modes")))


def _waterfall(path: Path, node: int | None = None, dof: str | None = None, rpm: bool = False):
    """From a run file, the waterfall of ``node`` (default 1) and ``dof`` (default whirl); else a waterfall file's."""
    if peek_kind(path, "run or waterfall") == "run":
        node, dof = node or 1, dof or "whirl"
        return plot_waterfall(waterfall_from_run(path, node, dof), node, dof, rpm, title_of(read_case(path, "run")))
    if node is not None or dof is not None:
        raise InputError("node", None, "and {dof} apply to a run file; " + f"{path} is a computed waterfall", ("dof",))
    result = read_waterfall(path)
    return plot_waterfall(result, *waterfall_source(path), rpm, title_of(read_case(path, "waterfall")))


def _boundary(path: Path):
    return plot_boundary(read_boundary(path))


def _torque(path: Path, rpm: bool = False):
    """A run's drive and load torques, or a steady response's Sommerfeld diagram."""
    if peek_kind(path, "run or response") == "response":
        from ..simulation.response_io import read_response

        return plot_sommerfeld(read_response(path), rpm, title_of(read_case(path, "response")))
    return plot_torque(read_torques(path), rpm)


def _bode(path: Path, node: int | None = None, rpm: bool = False):
    from ..simulation.response_io import read_response

    return plot_bode(read_response(path), node, rpm, title_of(read_case(path, "response")))


def _polar(path: Path, node: int | None = None):
    from ..simulation.response_io import read_response

    return plot_polar(read_response(path), node, title_of(read_case(path, "response")))


@dataclass(frozen=True)
class Kind:
    """How files become one kind of figure: ``draw(files or file, **options)``, the options it takes."""

    draw: Callable[..., object]
    options: tuple[str, ...]
    overlay: bool = False  # takes several run files, one line each


KINDS = {
    "time": Kind(_time, ("node", "dof", "envelope", "window"), overlay=True),
    "spin": Kind(_spin, ("rpm", "window"), overlay=True),
    "orbit": Kind(_orbit, ("node", "window"), overlay=True),
    "campbell": Kind(_campbell, ("rpm",)),
    "modes": Kind(_modes, ()),
    "waterfall": Kind(_waterfall, ("node", "dof", "rpm")),
    "boundary": Kind(_boundary, ()),
    "torque": Kind(_torque, ("rpm",)),
    "bode": Kind(_bode, ("node", "rpm")),
    "polar": Kind(_polar, ("node",)),
}


def plot_files(files: Files, kind: str, **options):
    """The figure of ``kind`` (a key of :data:`KINDS`) from ``files``; options left None or False are defaults.

    An option that the kind does not take, or several files for a kind that shows one, is an InputError.
    """
    if kind not in KINDS:
        raise InputError("kind", repr(kind), f"expected one of {', '.join(KINDS)}")
    spec = KINDS[kind]
    given = {name: value for name, value in options.items() if value is not None and value is not False}
    extra = sorted(set(given) - set(spec.options))
    if extra:
        raise InputError(extra[0], None, "does not apply to {kind} " + kind, ("kind",))
    paths = [Path(files)] if isinstance(files, str | Path) else [Path(f) for f in files]
    if spec.overlay:
        return spec.draw(paths, **given)
    if len(paths) != 1:
        raise InputError("kind", None, f"{kind} shows one file, got {len(paths)}")
    try:
        return spec.draw(paths[0], **given)
    except NothingToPlot as exc:
        raise CaseError(f"{paths[0]}: {exc}") from None
