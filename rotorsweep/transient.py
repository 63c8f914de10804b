"""Time integration of the run-up with ``scipy.integrate.solve_ivp``, streamed in chunks.

State ``y = (eta, psi, eta_d, psi_d, W_drive, W_load, W_diss)``: the coordinates of
``dynamics.RotorDynamics``, their rates, and three work integrals (J) integrated with the
motion so that the energy ledger is as accurate as the solution itself.  Integration
proceeds chunk by chunk (``run.chunk`` seconds); each chunk's samples at ``run.output_rate``
are yielded, so memory does not grow with the duration.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .drive import DriveLaw
from .dynamics import RotorDynamics
from .errors import SolverError
from .kernels import equations_of_motion


class RunupProblem:
    """Right-hand side of the first-order system for one rotor, drive law and load torque.

    ``rhs(t, y)`` evaluates the compiled kernel (``kernels.equations_of_motion``); with
    ``compiled=False`` it is ``reference_rhs``, from the numpy ``RotorDynamics.mass_and_forces``.
    """

    def __init__(self, dynamics: RotorDynamics, drive: DriveLaw, load_torque: float = 0.0, compiled: bool = True):
        self.dynamics = dynamics
        self.drive = drive
        self.load_torque = float(load_torque)
        self._speed_index = 2 * dynamics.size + 1
        self.rhs = self._compiled_rhs() if compiled else self.reference_rhs

    @property
    def size(self) -> int:
        return 2 * self.dynamics.size + 5

    def split(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``q, q_d`` and the work integrals of a state (or of states in columns)."""
        n = self.dynamics.size + 1
        return y[:n], y[n : 2 * n], y[2 * n :]

    def initial_state(self) -> np.ndarray:
        y = np.zeros(self.size)
        y[self._speed_index] = self.drive.initial_speed
        return y

    def warm_up(self) -> None:
        """Compile (or load from numba's cache) every kernel the run uses, before any output exists.

        A Ctrl-C during compilation would be swallowed inside numba's callbacks; after this, the
        integration loop is the only place it can land.
        """
        y = self.initial_state()[:, None]
        self.rhs(0.0, y[:, 0])
        q, qd, _ = self.split(y)
        self.dynamics.energies(q, qd)

    def accelerations(self, t: float, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, float, float]:
        """Solve Lagrange's equations for ``q_dd``; also return the drive and load torques (N m)."""
        m, f = self.dynamics.mass_and_forces(q, qd)
        load = self.load_torque * np.sign(qd[-1])
        if self.drive.prescribed:
            psidd = self.drive.acceleration(t)
            etadd = np.linalg.solve(m[:-1, :-1], f[:-1] - m[:-1, -1] * psidd)
            torque = float(m[-1, :-1] @ etadd + m[-1, -1] * psidd - f[-1] + load)
            return np.append(etadd, psidd), torque, load
        torque = self.drive.torque(t, qd[-1])
        f[-1] += torque - load
        return np.linalg.solve(m, f), torque, load

    def _compiled_rhs(self) -> Callable[[float, np.ndarray], np.ndarray]:
        """``rhs(t, y) = y_d``: rates, accelerations, and drive, load and dissipated power (W).

        The compiled kernel with this problem's operators and drive law bound once: solve_ivp
        calls it some 10^5 times per run, and each attribute lookup here would cost on each call.
        """
        kernel, operators, load, drive = equations_of_motion, self.dynamics.kernel_arguments(), self.load_torque, self.drive
        if drive.prescribed:
            acceleration = drive.acceleration
            return lambda t, y: kernel(y, 0.0, acceleration(t), load, *operators)
        torque, speed, free = drive.torque, self._speed_index, math.nan
        return lambda t, y: kernel(y, torque(t, y[speed]), free, load, *operators)

    def reference_rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """The same right-hand side from the numpy statement of the equations (slow, readable)."""
        q, qd, _ = self.split(y)
        qdd, torque, load = self.accelerations(t, q, qd)
        dissipated = float(self.dynamics.dissipation_power(q, qd))
        return np.concatenate((qd, qdd, (torque * qd[-1], load * qd[-1], dissipated)))

    def absolute_tolerance(self, atol: float, basis_scale: float, frequency: float) -> np.ndarray:
        """Per-component ``atol``: ``atol`` (m) on displacements, scaled to modal coordinates and rates."""
        r = self.dynamics.size
        tol = np.empty(self.size)
        tol[:r] = atol / basis_scale
        tol[r] = 1e-6
        tol[r + 1 : 2 * r + 1] = atol / basis_scale * frequency
        tol[2 * r + 1] = 1e-6
        tol[2 * r + 2 :] = 1e-9
        return tol


@dataclass(frozen=True)
class Chunk:
    """Samples ``t`` (s) and states ``y`` (state, sample) of one integration chunk, plus solver counts."""

    t: np.ndarray
    y: np.ndarray
    nfev: int
    njev: int
    nlu: int


def integrate(
    problem: RunupProblem,
    duration: float,
    output_rate: float,
    chunk: float,
    rtol: float,
    atol: np.ndarray | float,
    method: str,
    y0: np.ndarray | None = None,
) -> Iterator[Chunk]:
    """Integrate from ``t = 0`` to ``duration``; yield the initial sample, then each chunk's samples.

    Raises ``SolverError`` when ``solve_ivp`` fails (step size underflow, singular matrix, ...).
    """
    y = problem.initial_state() if y0 is None else np.asarray(y0, dtype=float)
    n_samples = int(np.floor(duration * output_rate + 1e-9)) + 1
    t_samples = np.arange(n_samples) / output_rate
    per_chunk = max(1, int(round(chunk * output_rate)))
    yield Chunk(t_samples[:1], y[:, None], 0, 0, 0)
    start = 0
    while start < n_samples - 1:
        stop = min(start + per_chunk, n_samples - 1)
        t0, t1 = t_samples[start], t_samples[stop]
        try:
            with np.errstate(over="ignore", invalid="ignore"):  # rejected trial steps may overflow
                sol = solve_ivp(problem.rhs, (t0, t1), y, method=method, t_eval=t_samples[start + 1 : stop + 1],
                                rtol=rtol, atol=atol)
        except (np.linalg.LinAlgError, ValueError, FloatingPointError) as exc:
            raise SolverError(f"the solver failed near t = {t0:.6g} s: {exc}") from exc
        if sol.status != 0 or not np.all(np.isfinite(sol.y)):
            raise SolverError(f"the solver failed between t = {t0:.6g} s and {t1:.6g} s: {sol.message}")
        y = sol.y[:, -1]
        yield Chunk(sol.t, sol.y, sol.nfev, sol.njev, sol.nlu)
        start = stop
