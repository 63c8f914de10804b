"""The paper's figures from rotorsweep result files (``rotorsweep plot``); needs the ``plot`` extra.

Every ``plot_*`` function returns a matplotlib Figure; :func:`save` writes it as PNG, PDF or SVG.
matplotlib is imported on first use (with the Agg backend when there is no display), so the rest
of rotorsweep works without it.  Kinds that accept several run files (``time``, ``spin``,
``orbit``) overlay one line per file, labelled by the case keys whose values differ.
"""

from __future__ import annotations

import inspect
import json
import os
import sys
import tomllib
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .errors import CaseError
from .fem import DOFS_PER_NODE, U, V
from .h5io import as_array, read_string_attr
from .modes_io import RPM_PER_RAD_S, read_modes
from .readers import FileKindError, case_title, open_result, peek_kind, require_samples
from .waterfall import (
    ORDERS,
    read_signal,
    read_waterfall,
    waterfall_from_run,
    waterfall_source,
)

OKABE_ITO = ("#0072B2", "#D55E00", "#009E73", "#E69F00", "#CC79A7", "#56B4E9", "#000000", "#F0E442")
"""Colour-blind-safe line colours (Okabe & Ito), in the order they are used."""
GREY = "#7f7f7f"
COLORMAP = "viridis"
FIGSIZE = (8.0, 5.0)  # inches; at DPI, 800 x 500 px
DPI = 100
FORMATS = (".png", ".pdf", ".svg")
SYMBOL = {"u": "u", "v": "v", "phi": "φ", "theta": "θ", "whirl": "whirl"}
DISPLAY = {"m": ("mm", 1e3), "rad": ("mrad", 1e3)}
"""Plotted unit and factor for each SI unit of a response."""
Paths = str | Path | Sequence[str | Path]


def _pyplot():
    """matplotlib.pyplot, on the Agg backend when there is no display; CaseError if not installed."""
    try:
        import matplotlib
    except ImportError:
        raise CaseError("plotting needs matplotlib: pip install 'rotorsweep[plot]'") from None
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


# --- pure helpers ------------------------------------------------------------------------------


def parse_window(text: str) -> tuple[float | None, float | None]:
    """``"T0:T1"`` (s; either end may be empty) as ``(t0, t1)``; CaseError naming ``--window``."""
    parts = text.split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        t0, t1 = (float(p) if p.strip() else None for p in parts)
    except ValueError:
        raise CaseError(f"--window {text!r}: expected T0:T1 in s, e.g. 5.8:6.2 or 10:") from None
    if t0 is not None and t1 is not None and t1 <= t0:
        raise CaseError(f"--window {text!r}: T1 must be greater than T0")
    return t0, t1


def window_slice(time: np.ndarray, window: tuple[float | None, float | None] | None) -> slice:
    """The samples of ``time`` (s, ascending) inside ``window`` (inclusive); CaseError if there are none."""
    t0, t1 = window or (None, None)
    start = 0 if t0 is None else int(np.searchsorted(time, t0, side="left"))
    stop = time.size if t1 is None else int(np.searchsorted(time, t1, side="right"))
    if stop <= start:
        given = ":".join("" if t is None else f"{t:g}" for t in (t0, t1))
        raise CaseError(f"--window {given}: no samples (the run covers {time[0]:g} to {time[-1]:g} s)")
    return slice(start, stop)


def local_maxima(y: np.ndarray) -> np.ndarray:
    """Indices of the local maxima of ``y`` (the first sample of a flat top)."""
    step = np.diff(y)
    return np.flatnonzero((step[:-1] > 0) & (step[1:] <= 0)) + 1


def flatten(tree: dict, prefix: str = "") -> dict[str, object]:
    """Dotted keys of a case dictionary, with 0-based indices into arrays (as ``--set`` spells them)."""
    flat: dict[str, object] = {}
    items = tree.items() if isinstance(tree, dict) else enumerate(tree)
    for key, value in items:
        name = f"{prefix}{key}"
        if isinstance(value, dict | list):
            flat.update(flatten(value, name + "."))
        else:
            flat[name] = value
    return flat


def _format(value: object) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    return json.dumps(value) if isinstance(value, str) else str(value)


def case_labels(cases: Sequence[str], names: Sequence[str]) -> list[str]:
    """One label per case TOML: ``key = value`` for every key whose value differs between the cases.

    Falls back to ``names`` (the file names) when the cases are identical.
    """
    flats = [flatten(tomllib.loads(case)) for case in cases]
    keys = sorted({key for flat in flats for key in flat})
    differing = [key for key in keys if len({_format(flat.get(key, "–")) for flat in flats}) > 1]
    if not differing:
        return list(names)
    return [", ".join(f"{key} = {_format(flat.get(key, '–'))}" for key in differing) for flat in flats]


def centreline(shape: np.ndarray) -> np.ndarray:
    """Deflection of each node of a mode shape (n_dofs,) at the instant the peak node is farthest out.

    The shape is stored with its peak translation real, so at phase 0 the peak node is displaced
    by ``(Re u_p, Re v_p)``; every node's ``(Re u, Re v)`` is projected on that direction.
    """
    u, v = shape[U::DOFS_PER_NODE].real, shape[V::DOFS_PER_NODE].real
    peak = np.argmax(np.hypot(u, v))
    direction = np.array([u[peak], v[peak]]) / np.hypot(u[peak], v[peak])
    return u * direction[0] + v * direction[1]


def branch_segments(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Segments (n - 1, branch, 2 points, xy) joining consecutive points of each column of ``y`` (n, branch)."""
    points = np.stack([np.broadcast_to(x[:, None], y.shape), y], axis=-1)
    return np.stack([points[:-1], points[1:]], axis=2)


# --- file access -------------------------------------------------------------------------------


def _paths(files: Paths) -> list[Path]:
    return [Path(files)] if isinstance(files, str | Path) else [Path(f) for f in files]


def _case(path: Path, kind: str) -> str:
    """The case TOML of the rotorsweep file ``path`` of ``kind``; FileKindError if it is not TOML."""
    with open_result(path, kind) as f:
        case = read_string_attr(f, "case")
    try:
        tomllib.loads(case)
    except tomllib.TOMLDecodeError:
        raise FileKindError(f"{path}: damaged {kind} file: its 'case' attribute is not TOML") from None
    return case


def plain(text: str) -> str:
    """``text`` drawn as written: its ``$`` escaped, so matplotlib does not read it as mathtext."""
    return text.replace("$", r"\$")


def _title(cases: Sequence[str]) -> str:
    """The case title shared by every case (shortened, mathtext escaped), else empty."""
    titles = {case_title(case) for case in cases}
    return plain(titles.pop()) if len(titles) == 1 else ""


def _labels(paths: Sequence[Path]) -> tuple[str, list[str | None]]:
    """Title and one legend label per run file (None for a single file)."""
    cases = [_case(p, "run") for p in paths]
    labels = case_labels(cases, [p.name for p in paths]) if len(paths) > 1 else [None]
    return _title(cases), [None if label is None else plain(label) for label in labels]


def _spin(path: Path) -> tuple[np.ndarray, ...]:
    """Time (s), spin angle (rad) and speed (rad/s), forward critical speeds (rad/s), captured index and speed."""
    with open_result(path, "run") as f:
        require_samples(f, path)
        time, angle, speed = (as_array(f[name]) for name in ("time", "spin/angle", "spin/speed"))
        judged = as_array(f["verdict/critical_speed"]) if "verdict" in f else np.empty(0)
        forward = judged if judged.size else as_array(f["critical_speeds/forward"])
        captured = int(f["verdict"].attrs["captured_index"]) if "verdict" in f else 0
        at = float(f["verdict"].attrs["captured_speed"]) if captured else np.nan
    return time, angle, speed, forward, captured, at


def _response_units(dof: str) -> tuple[str, float]:
    return DISPLAY["rad" if dof in ("phi", "theta") else "m"]


def _speed_units(rpm: bool) -> tuple[str, float]:
    return ("rpm", RPM_PER_RAD_S) if rpm else ("rad/s", 1.0)


# --- figures -----------------------------------------------------------------------------------


def _figure(title: str, rows: int = 1):
    """A constrained-layout figure of ``rows`` axes sharing x, with the Okabe-Ito colour cycle."""
    fig = _pyplot().figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    for ax in axes:
        ax.set_prop_cycle(color=OKABE_ITO)
        ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    return fig, axes


def _legend(ax, labels: Sequence[str | None]) -> None:
    if labels[0] is not None:
        ax.legend(fontsize="small")


def plot_time(
    files: Paths, node: int = 1, dof: str = "u", envelope: bool = False, window: tuple | None = None
):
    """A node's ``dof`` (u, v, phi, theta) against time (Figs 9-14); ``envelope``: local maxima only (Figs 17-30).

    ``window`` is ``(t0, t1)`` in s, either end None for open.
    """
    if dof == "whirl":
        raise CaseError("--dof whirl: --kind time plots one of u, v, phi, theta")
    paths = _paths(files)
    title, labels = _labels(paths)
    unit, factor = _response_units(dof)
    fig, (ax,) = _figure(title)
    for path, label in zip(paths, labels):
        time, _, signal = read_signal(path, node, dof)
        part = window_slice(time, window)
        t, y = time[part], signal[part] * factor
        if envelope:
            peaks = local_maxima(y)
            t, y = t[peaks], y[peaks]
        ax.plot(t, y, lw=1.0 if envelope else 0.6, label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"{'maxima of ' if envelope else ''}{SYMBOL[dof]} at node {node} ({unit})")
    _legend(ax, labels)
    return fig


def plot_spin(files: Paths, rpm: bool = False, window: tuple | None = None):
    """Spin angle and spin speed against time (Figs 15-16, 19-20) with the critical speeds and any capture."""
    paths = _paths(files)
    title, labels = _labels(paths)
    unit, factor = _speed_units(rpm)
    fig, (angle_ax, speed_ax) = _figure(title, rows=2)
    criticals: set[tuple[int, float]] = set()  # (number, speed) of every file's forward critical speeds
    labelled = False
    for path, label in zip(paths, labels):
        time, angle, speed, forward, captured, at = _spin(path)
        part = window_slice(time, window)
        at *= factor
        criticals.update(enumerate(forward.tolist(), start=1))
        if captured:
            capture = f"captured at critical {captured} ({at:.1f} {unit})"
            label = capture if label is None else f"{label}: {capture}"
        angle_ax.plot(time[part], angle[part], label=label)
        speed_ax.plot(time[part], speed[part] * factor, label=label)
        labelled = labelled or label is not None
    for number in sorted({number for number, _ in criticals}):
        speeds = sorted(critical * factor for n, critical in criticals if n == number)  # one per distinct rotor
        for level in speeds:
            speed_ax.axhline(level, color=GREY, ls=":", lw=1)
        span = f"{speeds[0]:.1f}" if len(speeds) == 1 else f"{speeds[0]:.1f} to {speeds[-1]:.1f}"
        speed_ax.annotate(
            f"critical {number} ({span} {unit})", (0.01, speeds[-1]), xycoords=("axes fraction", "data"),
            xytext=(0, 3), textcoords="offset points", color=GREY, fontsize="small",
        )
    angle_ax.set_ylabel("spin angle ψ (rad)")
    speed_ax.set_ylabel(f"spin speed ({unit})")
    speed_ax.set_xlabel("time (s)")
    if labelled:
        speed_ax.legend(fontsize="small")
    return fig


def plot_orbit(files: Paths, node: int = 1, window: tuple | None = None):
    """The x-y orbit (u, v) of a node over a time window, equal aspect."""
    paths = _paths(files)
    title, labels = _labels(paths)
    unit, factor = DISPLAY["m"]
    fig, (ax,) = _figure(title)
    spans = []
    for path, label in zip(paths, labels):
        time, _, whirl = read_signal(path, node, "whirl")
        part = window_slice(time, window)
        ax.plot(whirl[part].real * factor, whirl[part].imag * factor, lw=0.6, label=label)
        spans += [time[part][0], time[part][-1]]
    ax.set_title(f"orbit of node {node}, t = {min(spans):g} to {max(spans):g} s", fontsize="medium")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"u at node {node} ({unit})")
    ax.set_ylabel(f"v at node {node} ({unit})")
    _legend(ax, labels)
    return fig


def plot_campbell(file: str | Path, rpm: bool = False):
    """Campbell diagram: whirl branches coloured by damping ratio, 1X and 2X lines, critical speeds marked."""
    modal = read_modes(file)
    fig, (ax,) = _figure(_title([_case(Path(file), "modes")]))
    from matplotlib.cm import ScalarMappable
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize
    from matplotlib.lines import Line2D

    unit, factor = _speed_units(rpm)
    c, s = modal.campbell, modal.critical_speeds
    x, y = c.speed * factor, c.frequency * factor
    segments = branch_segments(x, y)
    zeta = 0.5 * (c.damping_ratio[:-1] + c.damping_ratio[1:])
    sense = np.sign(c.whirl[:-1] + c.whirl[1:])
    norm = Normalize(c.damping_ratio.min(), c.damping_ratio.max())
    for whirl, style in ((1, "-"), (-1, "--"), (0, ":")):
        chosen = sense == whirl
        if chosen.any():
            lines = LineCollection(segments[chosen], cmap=COLORMAP, norm=norm, linestyles=style, lw=2)
            lines.set_array(zeta[chosen])
            ax.add_collection(lines)
    fig.colorbar(ScalarMappable(norm, COLORMAP), ax=ax, label="damping ratio ζ (1)")
    for order, color in zip(ORDERS, ("black", GREY)):
        ax.plot(x, order * x, color=color, lw=1, label=f"{order}X")
    ax.plot(s.forward * factor, s.forward * factor, "o", color="black", label="forward critical speeds")
    ax.plot(s.backward * factor, s.backward * factor, "o", mfc="white", color="black",
            label="backward critical speeds")
    for number, critical in enumerate(s.forward * factor, start=1):
        ax.annotate(f"{number}: {critical:.0f}", (critical, critical), xytext=(6, -12), textcoords="offset points",
                    fontsize="small")
    ax.set_xlim(x.min(), x.max())
    ax.set_ylim(0, 1.05 * y.max())
    handles = ax.get_legend_handles_labels()[0] + [
        Line2D([], [], color=GREY, ls="-", lw=2, label="forward whirl"),
        Line2D([], [], color=GREY, ls="--", lw=2, label="backward whirl"),
    ]
    fig.legend(handles=handles, fontsize="small", loc="outside lower center", ncols=3)
    ax.set_xlabel(f"spin speed ({unit})")
    ax.set_ylabel(f"damped natural frequency ({'cycles/min' if rpm else 'rad/s'})")
    return fig


def plot_modes(file: str | Path):
    """Deformed centreline of the mode shape at each forward critical speed against z (Figs 6-8)."""
    modal = read_modes(file)
    s = modal.critical_speeds
    forward = np.flatnonzero(s.whirl > 0)
    if not forward.size:
        raise CaseError(f"{file}: no forward critical speed up to the Campbell diagram's top speed")
    fig, (ax,) = _figure(_title([_case(Path(file), "modes")]))
    for number, index in enumerate(forward, start=1):
        ax.plot(modal.z, centreline(s.mode_shape[index]), marker="o", ms=3,
                label=f"critical {number} ({s.speed[index]:.1f} rad/s)")
    ax.axhline(0.0, color=GREY, lw=0.8)
    ax.set_xlabel("axial position z (m)")
    ax.set_ylabel("normalised deflection (1)")
    ax.legend(fontsize="small")
    return fig


def plot_waterfall(file: str | Path, node: int | None = None, dof: str | None = None, rpm: bool = False):
    """Spectrum against spin speed as a colour map (Figs 35-37) with the order lines.

    ``file`` is a waterfall file, or a run file whose waterfall is computed for ``node`` and ``dof``.
    """
    path = Path(file)
    kind = "run" if peek_kind(path, "run or waterfall") == "run" else "waterfall"
    if kind == "run":
        node, dof = node or 1, dof or "whirl"
        result = waterfall_from_run(path, node, dof)
    else:
        result = read_waterfall(path)
        if node is not None or dof is not None:
            raise CaseError(f"--node and --dof apply to a run file; {path} is a computed waterfall")
        node, dof = waterfall_source(path)
    fig, (ax,) = _figure(_title([_case(path, kind)]))
    from matplotlib import colormaps
    from matplotlib.colors import LogNorm

    unit, factor = _speed_units(rpm)
    amplitude_unit, scale = _response_units(dof)
    amplitude = result.amplitude * scale
    top = amplitude.max()
    cmap = colormaps[COLORMAP]
    mesh = ax.pcolormesh(
        result.frequency * factor, result.speed * factor, amplitude, shading="nearest",
        norm=LogNorm(top * 1e-3, top) if top > 0 else None, cmap=cmap.with_extremes(under=cmap(0.0), bad=cmap(0.0)),
        rasterized=True,
    )
    fig.colorbar(mesh, ax=ax, label=f"{SYMBOL[dof]} amplitude at node {node} ({amplitude_unit})")
    speed = result.speed * factor
    signs = (1, -1) if result.frequency.min() < 0 else (1,)
    for order in ORDERS:
        for sign in signs:
            ax.plot(sign * order * speed, speed, color="white", ls="--", lw=0.8)
            ax.annotate(f"{sign * order}X", (sign * order * speed[-1], speed[-1]), xytext=(0, -12),
                        textcoords="offset points", color="white", ha="center", fontsize="small")
    reach = (max(ORDERS) + 1) * np.abs(speed).max()
    lowest = max(-reach, result.frequency.min() * factor) if len(signs) == 2 else 0.0
    ax.set_xlim(lowest, min(reach, result.frequency.max() * factor))
    frequency_unit = "cycles/min" if rpm else "rad/s"
    ax.set_xlabel(f"frequency{', < 0: backward whirl' if len(signs) == 2 else ''} ({frequency_unit})")
    ax.set_ylabel(f"spin speed ({unit})")
    return fig


def plot_boundary(file: str | Path):
    """Stability boundary of a boundary study (Figs 38-39): thresholds with brackets, linear and cubic fits."""
    path = Path(file)
    with open_result(path, "boundary") as f:
        vary, threshold = as_array(f["vary"]), as_array(f["threshold"])
        low, high = as_array(f["bracket_low"]), as_array(f["bracket_high"])
        linear, cubic = as_array(f["fit/linear"]), as_array(f["fit/cubic"])
        vary_unit, threshold_unit = read_string_attr(f["vary"], "units"), read_string_attr(f["threshold"], "units")
        vary_key, search_key = read_string_attr(f, "vary_key"), read_string_attr(f, "search_key")
        critical = int(f.attrs["critical"])
    found = np.isfinite(threshold)
    if not found.any():
        raise CaseError(f"{path}: no search found a threshold (see the status column of boundary.csv): nothing to plot")
    fig, (ax,) = _figure(_title([_case(path, "boundary")]))
    ax.set_title(f"boundary of the passage through critical {critical}", fontsize="medium")
    ax.errorbar(vary, threshold, yerr=[threshold - low, high - threshold], fmt="o", capsize=3, label="threshold")
    x = np.linspace(np.min(vary), np.max(vary), 200)
    fits = [(name, c, style) for name, c, style in (("linear fit", linear, "-"), ("cubic fit", cubic, "--"))
            if np.all(np.isfinite(c))]  # a fit needs more points than succeeded searches may give
    for name, coefficients, style in fits:
        ax.plot(x, np.polyval(coefficients, x), color="black" if style == "-" else GREY, ls=style, label=name)
    edge = np.polyval(fits[-1][1], x) if fits else np.interp(x, vary[found], threshold[found])
    bottom, top = ax.get_ylim()
    # the study's runs pass for every search value above the threshold (rotorsweep.boundary)
    ax.fill_between(x, edge, top, color=OKABE_ITO[2], alpha=0.12, lw=0, label=f"stable: passes critical {critical}")
    ax.fill_between(x, bottom, edge, color=OKABE_ITO[1], alpha=0.12, lw=0,
                    label=f"unstable: does not pass critical {critical}")
    ax.set_ylim(bottom, top)
    ax.set_xlabel(f"{vary_key} ({vary_unit})")
    ax.set_ylabel(f"{search_key} ({threshold_unit})")
    ax.legend(fontsize="small")
    return fig


def plot_torque(file: str | Path, rpm: bool = False):
    """Drive and load torque (N m) against spin speed along a run, with the critical speeds judged.

    A trip shows as the drive torque dropping to 0; where a controlled drive's limit clips its
    controller, the drive torque is marked.
    """
    path = Path(file)
    with open_result(path, "run") as f:
        require_samples(f, path)
        if "spin/drive_torque" not in f:
            raise CaseError(f"{path}: this run file records no torques (written before rotorsweep 0.2)")
        speed, drive, load = (as_array(f[name]) for name in ("spin/speed", "spin/drive_torque", "spin/load_torque"))
        limited = as_array(f["spin/torque_limited"]).astype(bool) if "spin/torque_limited" in f else None
        judged = as_array(f["verdict/critical_speed"]) if "verdict" in f else np.empty(0)
        title = _title([_case(path, "run")])
    unit, factor = _speed_units(rpm)
    fig, (ax,) = _figure(title)
    ax.plot(speed * factor, drive, lw=0.8, label="drive torque")
    ax.plot(speed * factor, load, lw=0.8, label="load torque")
    if limited is not None and limited.any():
        ax.plot(speed[limited] * factor, drive[limited], ".", ms=2, label="drive torque at its limit")
    for critical in np.unique(judged):
        ax.axvline(critical * factor, color=GREY, ls=":", lw=1)
    ax.set_xlabel(f"spin speed ({unit})")
    ax.set_ylabel("torque (N m)")
    ax.legend(fontsize="small")
    return fig


PLOTS = {
    "time": plot_time,
    "spin": plot_spin,
    "orbit": plot_orbit,
    "campbell": plot_campbell,
    "modes": plot_modes,
    "waterfall": plot_waterfall,
    "boundary": plot_boundary,
    "torque": plot_torque,
}
OVERLAY = ("time", "spin", "orbit")


def plot(files: Paths, kind: str, **options):
    """The figure of ``kind`` (a key of :data:`PLOTS`) from ``files``; options left None or False are defaults.

    An option that the kind does not take, or several files for a kind that shows one, is a CaseError.
    """
    if kind not in PLOTS:
        raise CaseError(f"--kind {kind!r}: expected one of {', '.join(PLOTS)}")
    function = PLOTS[kind]
    given = {name: value for name, value in options.items() if value is not None and value is not False}
    extra = sorted(set(given) - set(inspect.signature(function).parameters))
    if extra:
        raise CaseError(f"--{extra[0]} does not apply to --kind {kind}")
    paths = _paths(files)
    if kind in OVERLAY:
        return function(paths, **given)
    if len(paths) != 1:
        raise CaseError(f"--kind {kind} shows one file, got {len(paths)}")
    return function(paths[0], **given)


def save(fig, path: str | Path) -> None:
    """Write ``fig`` to ``path``; the format (png, pdf, svg) follows the suffix."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise CaseError(f"-o {path}: the file name must end in {', '.join(FORMATS)}")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)


# --- steady response (rotorsweep response) -----------------------------------------------------


def _response_node(response, node: int | None) -> int:
    """0-based index of ``node`` (1-based; default: the node of the largest orbit); CaseError naming --node."""
    count = response.z.size
    if node is None:
        return int(np.unravel_index(np.argmax(response.amplitude), response.amplitude.shape)[1])
    if not 1 <= node <= count:
        raise CaseError(f"--node {node}: the response has nodes 1..{count}")
    return node - 1


def plot_bode(file: str | Path, node: int | None = None, rpm: bool = False, ax=None):
    """Bode plot of a response file: a node's orbit (major semi-axis) and the phase of u against spin speed.

    Forward critical speeds are dashed lines, their peaks and half-power band marked.  ``ax`` is an
    optional pair of axes (amplitude, phase) to draw into.
    """
    from .response_io import read_response

    response = read_response(file)
    index = _response_node(response, node)
    if ax is None:
        ax = _figure(_title([_case(Path(file), "response")]), rows=2)[1]
    amplitude_ax, phase_ax = ax
    unit, factor = _speed_units(rpm)
    length_unit, scale = _response_units("u")
    speed = response.speed * factor
    amplitude_ax.plot(speed, response.amplitude[:, index] * scale, label=f"node {index + 1}, major semi-axis")
    phase_ax.plot(speed, np.degrees(np.unwrap(response.phase[:, index])), label="phase of u")
    c = response.criticals
    for k, critical in enumerate(c.get("speed", [])):
        for axis in (amplitude_ax, phase_ax):
            axis.axvline(critical * factor, color=GREY, ls="--", lw=0.8)
        low, high = c["node_half_power_low"][k, index], c["node_half_power_high"][k, index]
        if np.isfinite(low) and np.isfinite(high):
            amplitude_ax.axvspan(low * factor, high * factor, color=OKABE_ITO[2], alpha=0.12, lw=0)
        amplitude_ax.plot(c["node_peak_speed"][k, index] * factor, c["node_peak_amplitude"][k, index] * scale, "o",
                          color=OKABE_ITO[1], ms=4)
    amplitude_ax.set_ylabel(f"orbit ({length_unit})")
    phase_ax.set_ylabel("phase of u (deg)")
    phase_ax.set_xlabel(f"spin speed ({unit})")
    amplitude_ax.legend(fontsize="small")
    return amplitude_ax.figure


def plot_polar(file: str | Path, node: int | None = None, ax=None):
    """Polar (Nyquist) plot of a response file: the complex 1X amplitude U of a node's x deflection.

    The curve runs with the spin speed from the origin; the forward critical speeds are marked.
    ``ax`` is an optional axes to draw into.
    """
    from .response_io import read_response

    response = read_response(file)
    index = _response_node(response, node)
    if ax is None:
        ax = _figure(_title([_case(Path(file), "response")]))[1][0]
    length_unit, scale = _response_units("u")
    u = response.u[:, index] * scale
    ax.plot(u.real, u.imag, label=f"node {index + 1}, U = Re + i Im")
    for k, critical in enumerate(response.criticals.get("speed", [])):
        at = np.interp(critical, response.speed, u.real), np.interp(critical, response.speed, u.imag)
        ax.plot(*at, "o", color=OKABE_ITO[1], ms=4)
        ax.annotate(f"{critical:.0f} rad/s", at, xytext=(4, 4), textcoords="offset points", fontsize="small")
    ax.axhline(0.0, color=GREY, lw=0.8)
    ax.axvline(0.0, color=GREY, lw=0.8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"Re U ({length_unit})")
    ax.set_ylabel(f"Im U ({length_unit})")
    ax.legend(fontsize="small")
    return ax.figure


PLOTS.update(bode=plot_bode, polar=plot_polar)
