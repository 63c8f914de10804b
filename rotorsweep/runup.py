"""A run-up from a case to a result file: model, formulation choice, integration, verdict.

``method = "auto"`` integrates the Galerkin projection on the undamped modes at rest below
``cutoff_ratio`` (1.5) times the highest nominal spin speed of the run — counted at rest and at
that speed, where gyroscopic coupling has lowered the backward whirls — with the explicit DOP853.
The discarded modes lie above every excitation frequency (the unbalance force turns at the
spin speed) and respond to it quasi-statically; their share is added back to every reported
response by residual flexibility at the current spin speed (``reduction``), and more modes are
kept until the steady response so corrected is complete within ``run.completeness_tolerance``
across the run's speeds.  Removing them removes the stiffness that would otherwise hold the
explicit steps at their stability limit (docs/performance.md).  ``method = "full"`` integrates
every finite-element DOF with the implicit Radau method.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .case import Case, case_hash, case_to_toml
from .drive import DriveLaw, SpinLoad, drive_from_case, load_from_case
from .dynamics import RotorDynamics, reduce, rigid_spin
from .errors import SolverError
from .fem import DOFS_PER_NODE, PHI, THETA, U, V
from .h5io import atomic_h5, string_attr
from .modal import CriticalSpeeds, critical_speeds, modes_below
from .model import Bearings, RotorModel, build_model
from .reduction import ResidualResponse, complete_basis, modal_basis
from .results import RunWriter
from .transient import Chunk, RunupProblem, integrate
from .verdict import Passage, PassageTracker, Verdict, judge, passages_within_reach

CRITICAL_BASIS_RATIO = 5.0  # critical speeds of a run are found on the modes below this x the search speed
CRITICAL_BASIS_MODES = 24  # ... and on this many modes at least
RESIDUAL_RANGE = 1.05  # the residual table reaches this x the top nominal speed
NOMINAL_SAMPLES = 2000  # samples of the rigid rotor's speed over the run (reach and phases)
Progress = Callable[[float, float, int], None]  # (simulated time s, spin speed rad/s, criticals passed)


@dataclass(frozen=True)
class Formulation:
    """How the run is integrated: ``method`` (modal | full), ``integrator`` and the kept modes.

    ``residual`` adds the dropped modes' share to the response (None for the full model), and
    ``completeness`` is the largest relative error of the corrected steady response (1).
    """

    method: str
    integrator: str
    cutoff: float | None  # rad/s; None for the full model
    dynamics: RotorDynamics
    residual: ResidualResponse | None = None
    completeness: float = 0.0


def choose_formulation(
    case: Case, model: RotorModel, speed_range: tuple[float, float], campbell_basis: np.ndarray | None = None
) -> Formulation:
    """Resolve ``run.method`` and ``run.integrator`` (``auto``) for this case; see the module docstring.

    ``speed_range`` (rad/s) is the lowest and highest nominal spin speed of the run.  The modal
    cutoff also counts the modes below it at the top speed (on ``campbell_basis`` if given), so a
    backward whirl that gyroscopic coupling brings below the cutoff is kept.
    """
    method = "modal" if case.run.method == "auto" else case.run.method
    integrator = case.run.integrator
    if integrator == "auto":
        integrator = "DOP853" if method == "modal" else "Radau"
    if method != "modal":
        return Formulation(method, integrator, None, reduce(model, modal_basis(model, None)))
    low, top = speed_range
    cutoff = case.run.cutoff_ratio * max(top, 1.0)
    spinning = modes_below(model, cutoff, top, campbell_basis)
    reduced = complete_basis(
        model, cutoff, min(low, 0.0), RESIDUAL_RANGE * top + 1.0, case.run.completeness_tolerance,
        min_modes=max(2, spinning),
    )
    return Formulation(method, integrator, cutoff, reduce(model, reduced.basis), reduced.residual, reduced.completeness)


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


class Sampler:
    """Per-sample series (SI) of each chunk, keyed like the result file's datasets.

    The response is the integrated modes plus the dropped modes' correction, which needs the spin
    acceleration: the speed's central difference over the samples, carried across chunks.
    """

    def __init__(self, problem: RunupProblem, residual: ResidualResponse | None, bearings: Bearings):
        self.problem, self.residual, self.bearings = problem, residual, bearings
        self._previous: tuple[float, float] | None = None

    def spin_acceleration(self, t: np.ndarray, speed: np.ndarray) -> np.ndarray:
        """``psi_dd`` (rad/s^2) at the samples, from the speeds (with the previous chunk's last one)."""
        carried = self._previous is not None
        if carried:
            t, speed = np.append(self._previous[0], t), np.append(self._previous[1], speed)
        self._previous = (float(t[-1]), float(speed[-1]))
        if t.size < 2:
            return np.zeros(t.size)
        rate = np.gradient(speed, t)
        return rate[1:] if carried else rate

    def __call__(self, chunk: Chunk) -> dict[str, np.ndarray]:
        dyn = self.problem.dynamics
        q, qd, work = self.problem.split(chunk.y)
        x, xd = dyn.lateral(q), dyn.lateral(qd)  # (n_dofs, samples)
        if self.residual is not None:
            psidd = self.spin_acceleration(chunk.t, qd[-1])
            dx, dxd = self.residual.correction(q[-1], qd[-1], psidd)
            x, xd = x + dx, xd + dxd
        kinetic, potential = dyn.energies(q, qd)
        force = self.bearings.forces(x, xd, qd[-1])
        return self.problem.sample_torques(chunk.t, chunk.y, chunk.motion) | {
            "spin/angle": q[-1],
            "spin/speed": qd[-1],
            "response/u": x[U::DOFS_PER_NODE].T,
            "response/v": x[V::DOFS_PER_NODE].T,
            "response/phi": x[PHI::DOFS_PER_NODE].T,
            "response/theta": x[THETA::DOFS_PER_NODE].T,
            "bearing/force_x": force[0],
            "bearing/force_y": force[1],
            "energy/kinetic": kinetic,
            "energy/potential": potential,
            "energy/drive_work": work[0],
            "energy/load_work": work[1],
            "energy/dissipated": work[2],
        }


def nominal_speed(model: RotorModel, law: DriveLaw, load: SpinLoad, trip_time: float | None,
                  duration: float, compiled: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) and spin speeds (rad/s) of the rigid rotor (no vibration) under the same drive and load.

    The same problem as the run-up on no lateral coordinates: stick, trip and controller included.
    ``compiled=False`` takes the numpy statement of the equations (no compiled kernel to load).
    """
    rigid = RunupProblem(rigid_spin(model), law, load, trip_time, compiled)
    chunks = list(integrate(rigid, duration, NOMINAL_SAMPLES / duration, duration, 1e-9, 1e-9, "DOP853"))
    return np.concatenate([c.t for c in chunks]), np.concatenate([c.y[rigid.speed_index] for c in chunks])


@dataclass(frozen=True)
class RunPlan:
    """What a run-up needs before its file exists: the steps of :func:`plan_run`, in order.

    ``times`` (s) and ``nominal`` (rad/s): the rigid rotor's speed; ``criticals``: the linear model's
    critical speeds up to beyond the run's reach; ``passages``: those the verdict judges.
    """

    model: RotorModel
    law: DriveLaw
    load: SpinLoad
    times: np.ndarray
    nominal: np.ndarray
    criticals: CriticalSpeeds
    passages: list[Passage]
    formulation: Formulation


def plan_run(case: Case) -> RunPlan:
    """Model, drive and load, nominal speed, critical speeds and passages, formulation."""
    model = build_model(case)
    law = drive_from_case(case, model.spin_inertia)
    load = load_from_case(case)
    duration, trip = case.run.duration, case.drive.trip_time
    times, nominal = nominal_speed(model, law, load, trip, duration)
    top, low = float(nominal.max()), float(nominal.min())
    search = 1.25 * top * (1 + case.verdict.band) + 1.0
    # on the modes below 5x the search speed (24 at least): within ~3e-6 of the full model's, and
    # independent of the mesh size (the full first-order eigenproblem costs 14 s at 40 elements)
    basis = modal_basis(model, CRITICAL_BASIS_RATIO * search, min_modes=CRITICAL_BASIS_MODES)
    found = critical_speeds(model, max_speed=search, basis=basis)
    phases = (trip,) if trip is not None and trip < duration else ()
    passages = passages_within_reach(found.forward, times, nominal, phases)
    formulation = choose_formulation(case, model, (low, top), basis)
    return RunPlan(model, law, load, times, nominal, found, passages, formulation)


def run_case(case: Case, output: str | Path, progress: Progress | None = None, plan: RunPlan | None = None) -> RunSummary:
    """Run the case's run-up (planned by :func:`plan_run` unless ``plan`` is given) and write ``output``;
    the file always exists afterwards.

    A solver failure gives outcome ``failed``; Ctrl-C (KeyboardInterrupt) gives outcome
    ``interrupted`` and is re-raised once the file is closed.
    """
    started = time.perf_counter()
    plan = plan_run(case) if plan is None else plan
    model, law, load, formulation, found = plan.model, plan.law, plan.load, plan.formulation, plan.criticals
    duration, trip, top = case.run.duration, case.drive.trip_time, float(plan.nominal.max())
    dyn = formulation.dynamics
    problem = RunupProblem(dyn, law, load, trip)
    problem.warm_up()
    basis_scale = float(np.max(np.abs(dyn.basis)))
    atol = problem.absolute_tolerance(case.run.atol, basis_scale, formulation.cutoff or top or 1.0)
    tracker = PassageTracker(found.forward, plan.passages, case.verdict.band)
    sampler = Sampler(problem, formulation.residual, model.bearings)
    chunk_samples = max(1, int(round(case.run.chunk * case.run.output_rate)))

    outcome, message, interrupted = "running", "", False
    stats = {"nfev": 0, "njev": 0, "nlu": 0}
    verdict, held_since = None, float("nan")
    with atomic_h5(output) as f:
        string_attr(f, "kind", "run")
        string_attr(f, "case", case_to_toml(case))
        string_attr(f, "case_hash", case_hash(case))
        string_attr(f, "method", formulation.method)
        string_attr(f, "integrator", formulation.integrator)
        f.attrs["modes_kept"] = dyn.size if formulation.method == "modal" else 0
        f.attrs["modal_cutoff"] = formulation.cutoff if formulation.cutoff is not None else np.nan
        f.attrs["completeness"] = formulation.completeness
        f.attrs["units"] = "modal_cutoff: rad/s; completeness: 1; wall_time: s"
        writer = RunWriter(f, model.mesh.z, chunk_samples, model.bearings.node.size, controlled=law.states > 0)
        writer.write_criticals(found.forward, found.backward)
        try:
            for chunk in integrate(
                problem, duration, case.run.output_rate, case.run.chunk, case.run.rtol, atol, formulation.integrator
            ):
                values = sampler(chunk)
                writer.append(chunk.t, values)
                radial = np.hypot(values["response/u"], values["response/v"])
                tracker.update(chunk.t, values["spin/speed"], radial,
                               np.hypot(values["bearing/force_x"], values["bearing/force_y"]))
                held_since = chunk.held_since
                for key in stats:
                    stats[key] += getattr(chunk, key)
                if progress is not None:
                    progress(float(chunk.t[-1]), float(values["spin/speed"][-1]), int(tracker.passed().sum()))
        except SolverError as exc:
            outcome, message = "failed", str(exc)
        except KeyboardInterrupt:
            outcome, message, interrupted = "interrupted", "interrupted (SIGINT or SIGTERM)", True
        n = writer.trim()
        if n:  # an interrupt can only come before the first sample while the file is being set up
            final_speed = float(f["spin/speed"][n - 1])
            start = max(0, n - _tail_samples(final_speed, case))
            t_tail, speed_tail = f["time"][start:n], f["spin/speed"][start:n]
            nominal_rate = 0.0 if problem.prescribed(float(t_tail[-1])) else float(
                f["spin/drive_torque"][n - 1] - f["spin/load_torque"][n - 1]) / model.spin_inertia
            verdict = judge(
                tracker, t_tail, speed_tail, nominal_rate, case.verdict.capture_fraction,
                case.verdict.capture_revolutions, held_since,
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
    """Samples covering twice the capture window (``capture_revolutions`` at the final speed); 3 at rest."""
    if final_speed == 0.0:
        return 3
    window = case.verdict.capture_revolutions * 2 * np.pi / abs(final_speed)
    return int(min(2 * window * case.run.output_rate + 3, 1e9))
