"""The static equilibrium under gravity and the linearisation about it (docs/model.md, sect. 11).

At rest (``q_d = 0``) Lagrange's equations reduce to ``f_x(x, psi) = 0``: the bearings and the shaft
hold the weight of shaft, disks and unbalance masses,

    K x + [order 4] sum_k B_k' s_k (theta_k, phi_k) = W + sum_u m_u (J_u L_u)' g,
    s_k = EA_k/2 (theta_k^2 + phi_k^2),

linear at order 2 (one Newton step is exact) and hardening at order 4 (the membrane stretching).
Newton's method takes the residual from ``RotorDynamics.mass_and_forces`` itself, so the
equilibrium found on any basis is the one the run-up integrates from, and its tangent

    K_t(x) = K + sum_k [B_theta,k; B_phi,k]' H_k [B_theta,k; B_phi,k],
    H_k = EA_k/2 [[3 theta^2 + phi^2, 2 theta phi], [2 theta phi, theta^2 + 3 phi^2]],

(the Hessian of ``sum_k EA_k/8 (theta^2 + phi^2)^2``) is the stiffness of the modes and the
steady response about the sag.  The tangent leaves out the unbalance weight's own stiffness
(``m_u g eps``, some 10^-7 of the bearings' for the paper rotor): Newton then converges linearly
at that rate to the exact equilibrium of the exact residual.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import SolverError
from ..rotor.model import IMMOVABLE, LOCAL, RotorModel
from .dynamics import RotorDynamics, reduce

NEWTON_STEPS = 50
STEP_TOLERANCE = 1e-12  # Newton stops at a step this small relative to the largest coordinate


def stretching_tangent(dyn: RotorDynamics, eta: np.ndarray) -> np.ndarray:
    """The Hessian (r, r) of the order-4 stretching energy ``U_stretch`` of ``model.axial`` at ``eta``.

    With ``e_k = theta_k^2 + phi_k^2``: local ``sum_k a_k/8 e_k^2`` gives
    ``sum_k a_k [(theta_k t_k + phi_k p_k)(...)' + e_k/2 (t_k t_k' + p_k p_k')]`` (``t_k``, ``p_k`` the
    theta and phi rows); immovable ``(eta' S eta)^2 / 8`` with ``S = sum_k a_k (t_k t_k' + p_k p_k')``
    gives ``(eta' S eta)/2 S + (S eta)(S eta)'``; free has none, nor has order 2.
    """
    r, p = dyn.size, dyn.polar.size
    if dyn.order == 2 or dyn.axial_condition not in (LOCAL, IMMOVABLE):
        return np.zeros((r, r))
    rows_theta, rows_phi = dyn.fields[:p, :r], dyn.fields[p:, :r]
    if dyn.axial_condition == IMMOVABLE:
        membrane = rows_theta.T @ (dyn.axial[:, None] * rows_theta) + rows_phi.T @ (dyn.axial[:, None] * rows_phi)
        stretched = membrane @ eta
        return 0.5 * (eta @ stretched) * membrane + np.outer(stretched, stretched)
    th, ph = rows_theta @ eta, rows_phi @ eta
    half = 0.5 * dyn.axial
    tt, pp, tp = half * (3.0 * th * th + ph * ph), half * (th * th + 3.0 * ph * ph), dyn.axial * th * ph
    return (rows_theta.T @ (tt[:, None] * rows_theta) + rows_phi.T @ (pp[:, None] * rows_phi)
            + rows_theta.T @ (tp[:, None] * rows_phi) + rows_phi.T @ (tp[:, None] * rows_theta))


def static_equilibrium(dyn: RotorDynamics, psi: float = 0.0, start: np.ndarray | None = None) -> np.ndarray:
    """Lateral coordinates ``eta`` (r,) of the rotor at rest with spin angle ``psi`` (rad) under its weight.

    Newton on the exact residual ``f_x(eta, psi, q_d = 0)`` with the tangent ``K + stretching_tangent``.
    Zero without gravity.  Raises ``SolverError`` if it does not converge.
    """
    r = dyn.size
    eta = np.zeros(r) if start is None else np.array(start, dtype=float)
    if not dyn.weight.size and not (dyn.unbalance_mass.size and dyn.gravity.size):
        return eta
    rest = np.zeros(r + 1)

    def residual(eta: np.ndarray) -> np.ndarray:
        return dyn.mass_and_forces(np.append(eta, psi), rest)[1][:r]

    for _ in range(NEWTON_STEPS):
        step = np.linalg.solve(dyn.linear[:r, :r] + stretching_tangent(dyn, eta), residual(eta))
        eta = eta + step
        if np.abs(step).max() <= STEP_TOLERANCE * np.abs(eta).max():
            return eta
    raise SolverError(f"the static equilibrium under gravity did not converge in {NEWTON_STEPS} Newton steps "
                      f"(last step {np.abs(step).max() / np.abs(eta).max():.3g} of the deflection)")


def static_sag(model: RotorModel) -> np.ndarray:
    """The static deflection ``x`` (n_dofs,) of the full finite-element model under gravity (m, rad), at ``psi = 0``."""
    return static_equilibrium(reduce(model, np.eye(model.n_dofs)))


def about_equilibrium(model: RotorModel) -> RotorModel:
    """The linear model of ``rotorsweep modes`` and ``response``: linearised about the sag under gravity."""
    return model if model.gravity is None else linearised(model, static_sag(model))


def linearised(model: RotorModel, sag: np.ndarray) -> RotorModel:
    """The model whose stiffness is the tangent about the deflection ``sag`` (the model itself at order 2).

    At order 4 the stretching of the sagged shaft stiffens it: ``K -> K + stretching_tangent(sag)``.
    """
    if model.order == 2 or not np.any(sag):
        return model
    tangent = stretching_tangent(reduce(model, np.eye(model.n_dofs)), sag)
    return replace(model, stiffness=model.stiffness + tangent)
