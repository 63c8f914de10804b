"""A run-up from a case to a result file: model, formulation choice, integration, verdict.

``method = "auto"`` integrates the Galerkin projection on the undamped modes at rest below
``cutoff_ratio`` (1.5) times the highest nominal spin speed of the run — counted at rest and at
that speed, where gyroscopic coupling has lowered the backward whirls — plus any further modes
the quasi-static unbalance response needs (``run.static_tolerance``), with the explicit DOP853.
The discarded modes lie above every excitation frequency (the unbalance force turns at the
spin speed) and respond to it quasi-statically, within the static tolerance; removing them
removes the stiffness that would otherwise hold the explicit steps at their stability limit
(docs/performance.md).  ``method = "full"`` integrates every finite-element DOF with the
implicit Radau method.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .case import Case, case_hash, case_to_toml
from .drive import drive_from_case
from .dynamics import RotorDynamics, modal_basis, reduce
from .errors import SolverError
from .h5io import atomic_h5, string_attr
from .modal import critical_speeds, modes_below
from .model import RotorModel, build_model
from .results import RunWriter
from .transient import Chunk, RunupProblem, integrate
from .verdict import PassageTracker, Verdict, judge

CRITICAL_BASIS_RATIO = 5.0  # critical speeds of a run are found on the modes below this x the search speed
CRITICAL_BASIS_MODES = 24  # ... and on this many modes at least
Progress = Callable[[float, float, int], None]  # (simulated time s, spin speed rad/s, criticals passed)


@dataclass(frozen=True)
class Formulation:
    """How the run is integrated: ``method`` (modal | full), ``integrator`` and the kept modes."""

    method: str
    integrator: str
    cutoff: float | None  # rad/s; None for the full model
    dynamics: RotorDynamics


def choose_formulation(
    case: Case, model: RotorModel, top_speed: float, campbell_basis: np.ndarray | None = None
) -> Formulation:
    """Resolve ``run.method`` and ``run.integrator`` (``auto``) for this case; see the module docstring.

    The modal cutoff also counts the modes below it at ``top_speed`` (on ``campbell_basis`` if
    given), so a backward whirl that gyroscopic coupling brings below the cutoff is kept.
    """
    method = "modal" if case.run.method == "auto" else case.run.method
    integrator = case.run.integrator
    if integrator == "auto":
        integrator = "DOP853" if method == "modal" else "Radau"
    if method != "modal":
        return Formulation(method, integrator, None, reduce(model, modal_basis(model, None)))
    cutoff = case.run.cutoff_ratio * max(top_speed, 1.0)
    spinning = modes_below(model, cutoff, top_speed, campbell_basis)
    basis = modal_basis(model, cutoff, case.run.static_tolerance, min_modes=max(2, spinning))
    return Formulation(method, integrator, cutoff, reduce(model, basis))


@dataclass
class RunSummary:
    """What a run produced: outcome, verdict and counts; written to the file's root attributes."""

    path: Path
    outcome: str
    verdict: Verdict | None
    message: str = ""
    wall_time: float = 0.0
    stats: dict = field(default_factory=dict)

    def as_json(self) -> dict:
        base = {"outcome": self.outcome, "final_speed": None, "criticals": [], "captured": None}
        if self.verdict is not None:
            base.update(self.verdict.as_json())
            base["outcome"] = self.outcome
        base["file"] = str(self.path)
        base["wall_time"] = self.wall_time
        return base


def _samples(problem: RunupProblem, chunk: Chunk) -> dict[str, np.ndarray]:
    """Derived per-sample series (SI) of one chunk, keyed like the result file's datasets."""
    dyn = problem.dynamics
    q, qd, work = problem.split(chunk.y)
    x = dyn.lateral(q)  # (n_dofs, samples)
    kinetic, potential = dyn.energies(q, qd)
    return {
        "spin/angle": q[-1],
        "spin/speed": qd[-1],
        "response/u": x[0::4].T,
        "response/v": x[1::4].T,
        "response/phi": x[2::4].T,
        "response/theta": x[3::4].T,
        "energy/kinetic": kinetic,
        "energy/potential": potential,
        "energy/drive_work": work[0],
        "energy/load_work": work[1],
        "energy/dissipated": work[2],
    }


def run_case(case: Case, output: str | Path, progress: Progress | None = None) -> RunSummary:
    """Run the case's run-up and write ``output``; the file always exists afterwards.

    A solver failure gives outcome ``failed``; Ctrl-C (KeyboardInterrupt) gives outcome
    ``interrupted`` and is re-raised once the file is closed.
    """
    started = time.perf_counter()
    model = build_model(case)
    law = drive_from_case(case, model.polar_inertia)
    load = case.drive.load_torque
    duration = case.run.duration
    nominal = law.nominal_speed(np.linspace(0.0, duration, 201), model.polar_inertia, load)
    top = float(nominal.max())
    low = float(nominal.min())
    search = 1.25 * top * (1 + case.verdict.band) + 1.0
    # on the modes below 5x the search speed (24 at least): within ~3e-6 of the full model's, and
    # independent of the mesh size (the full first-order eigenproblem costs 14 s at 40 elements)
    basis = modal_basis(model, CRITICAL_BASIS_RATIO * search, min_modes=CRITICAL_BASIS_MODES)
    found = critical_speeds(model, max_speed=search, basis=basis)
    reach = (found.forward >= low) & (found.forward <= top)

    formulation = choose_formulation(case, model, top, basis)
    dyn = formulation.dynamics
    problem = RunupProblem(dyn, law, load)
    problem.warm_up()
    basis_scale = float(np.max(np.abs(dyn.basis)))
    atol = problem.absolute_tolerance(case.run.atol, basis_scale, formulation.cutoff or top or 1.0)
    tracker = PassageTracker(found.forward, reach, case.verdict.band)
    chunk_samples = max(1, int(round(case.run.chunk * case.run.output_rate)))

    outcome, message, interrupted = "running", "", False
    stats = {"nfev": 0, "njev": 0, "nlu": 0}
    verdict = None
    with atomic_h5(output) as f:
        string_attr(f, "case", case_to_toml(case))
        string_attr(f, "case_hash", case_hash(case))
        string_attr(f, "method", formulation.method)
        string_attr(f, "integrator", formulation.integrator)
        f.attrs["modes_kept"] = dyn.size if formulation.method == "modal" else 0
        f.attrs["modal_cutoff"] = formulation.cutoff if formulation.cutoff is not None else np.nan
        f.attrs["units"] = "modal_cutoff: rad/s; wall_time: s"
        writer = RunWriter(f, model.mesh.z, chunk_samples)
        writer.write_criticals(found.forward, found.backward)
        try:
            for chunk in integrate(
                problem, duration, case.run.output_rate, case.run.chunk, case.run.rtol, atol, formulation.integrator
            ):
                values = _samples(problem, chunk)
                writer.append(chunk.t, values)
                radial = np.hypot(values["response/u"], values["response/v"])
                tracker.update(chunk.t, values["spin/speed"], radial)
                for key in stats:
                    stats[key] += getattr(chunk, key)
                if progress is not None:
                    progress(float(chunk.t[-1]), float(values["spin/speed"][-1]), int((tracker.passed() & reach).sum()))
        except SolverError as exc:
            outcome, message = "failed", str(exc)
        except KeyboardInterrupt:
            outcome, message, interrupted = "interrupted", "interrupted (SIGINT or SIGTERM)", True
        n = writer.trim()
        if n:  # an interrupt can only come before the first sample while the file is being set up
            final_speed = float(f["spin/speed"][n - 1])
            start = max(0, n - _tail_samples(final_speed, case))
            t_tail, speed_tail = f["time"][start:n], f["spin/speed"][start:n]
            nominal_rate = _nominal_acceleration(law, final_speed, float(t_tail[-1]), model, load)
            verdict = judge(
                tracker, t_tail, speed_tail, nominal_rate, case.verdict.capture_fraction,
                case.verdict.capture_revolutions,
            )
            writer.write_verdict(verdict, case.verdict.model_dump())
        if outcome == "running":
            outcome = verdict.outcome
        string_attr(f, "outcome", outcome)
        string_attr(f, "message", message)
        wall = time.perf_counter() - started
        f.attrs["wall_time"] = wall
        for key, value in stats.items():
            f.attrs[key] = value
    summary = RunSummary(Path(output), outcome, verdict, message, wall, stats)
    if interrupted:
        raise KeyboardInterrupt
    return summary


def _tail_samples(final_speed: float, case: Case) -> int:
    """Samples covering twice the capture window (``capture_revolutions`` at the final speed)."""
    window = case.verdict.capture_revolutions * 2 * np.pi / max(abs(final_speed), 1e-9)
    return int(min(2 * window * case.run.output_rate + 3, 1e9))


def _nominal_acceleration(law, speed: float, t: float, model: RotorModel, load: float) -> float:
    """Spin acceleration (rad/s^2) of the rigid rotor at ``speed``: zero for a prescribed speed."""
    if law.prescribed:
        return 0.0
    return (law.torque(t, speed) - load * np.sign(speed)) / model.polar_inertia
