"""Steady synchronous (1X) unbalance response of the linear rotor (order 2 about the undeformed state).

At a constant spin speed ``Omega`` the unbalance point mass ``m`` at radius ``eps`` and angle
``alpha`` pushes its node with ``m eps Omega^2 (cos, sin)(psi + alpha)`` (eqs 9-10 at zero tilt),
and with ``m eps psi_dd (sin, -cos)(psi + alpha)`` while the spin accelerates.  Both are
``Re(F (Omega^2 - i psi_dd) e^{i psi})`` with the complex *unbalance vector*
``F = sum m eps e^{i alpha} (e_u - i e_v)``.  The steady orbit ``x = Re(X e^{i psi})`` solves

    Z(Omega) X = Omega^2 F,   Z(Omega) = K - Omega C_r J - Omega^2 M + i Omega (C + Omega G)

(``M`` with the unbalance point masses, ``G`` the gyroscopic matrix, ``C`` with the shaft's own
damping and ``-Omega C_r J`` the circulatory stiffness of its rotating damping), exactly for anisotropic and
cross-coupled bearings: the backward part of the orbit is in ``X`` too.  On a mass-normalised
basis ``Phi`` the Galerkin answer is ``Phi (Phi' Z Phi)^-1 Phi' Omega^2 F``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..rotor.fem import U, V, dof, nodal
from ..rotor.model import RotorModel, interpolation_weights, spin_generator


def unbalance_vector(model: RotorModel) -> np.ndarray:
    """``F = sum_u m_u eps_u e^{i alpha_u} (e_u - i e_v)`` (kg m) on every DOF: the force per unit ``Omega^2``."""
    force = np.zeros(model.n_dofs, dtype=complex)
    u = model.unbalances
    amplitude = u.mass * u.eccentricity * np.exp(1j * u.angle)
    np.add.at(force, dof(u.node, U), amplitude)
    np.add.at(force, dof(u.node, V), -1j * amplitude)
    return force


def dynamic_stiffness(model: RotorModel, speeds: np.ndarray) -> np.ndarray:
    """``Z(Omega) = K - Omega C_r J - Omega^2 M + i Omega (C + Omega G)`` (N/m), stacked over ``speeds`` (rad/s).

    ``K`` and ``C`` carry the bearing coefficients at each ``Omega`` (docs/model.md, sect. 12).
    """
    w = np.asarray(speeds, dtype=float)[:, None, None]
    if model.bearings.tabulated:  # the bearing coefficients at each speed
        stiffness, damping = model.stiffness_and_damping_at(w[:, 0, 0])
        z = stiffness - w**2 * model.linear_mass() + 1j * w * (damping + w * model.gyroscopic)
    else:
        z = model.stiffness - w**2 * model.linear_mass() + 1j * w * (model.damping + w * model.gyroscopic)
    if model.rotating_damping is not None:  # the circulatory stiffness -Omega C_r J of the rotating damping
        z = z - w * model.rotating_circulatory
    return z


def unit_response(model: RotorModel, speeds, basis: np.ndarray | None = None) -> np.ndarray:
    """``Z(Omega)^-1 F`` (n_speeds, n_dofs; m s^2): the 1X response per unit ``Omega^2``.

    With ``basis`` (n_dofs, r) the response of the Galerkin projection on it, mapped back.  The
    dense statement; :func:`response_function` is the same with the operators assembled once and
    banded solves for large models, and ``tests/verification/test_response.py`` holds the two together.
    """
    z = dynamic_stiffness(model, speeds)
    force = unbalance_vector(model)
    if basis is None:
        return np.linalg.solve(z, np.broadcast_to(force, z.shape[:2])[..., None])[..., 0]
    reduced = basis.T @ z @ basis
    modal_force = np.broadcast_to(force @ basis, reduced.shape[:2])
    return np.linalg.solve(reduced, modal_force[..., None])[..., 0] @ basis.T


def steady_response(model: RotorModel, speeds, basis: np.ndarray | None = None) -> np.ndarray:
    """Complex 1X amplitudes ``X`` (n_speeds, n_dofs; m and rad) of ``x = Re(X e^{i psi})``."""
    speeds = np.asarray(speeds, dtype=float)
    return speeds[:, None] ** 2 * unit_response(model, speeds, basis)


def orbit_axes(u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Major and minor semi-axes (m) of the ellipse ``(Re(u e^{i psi}), Re(v e^{i psi}))``.

    The orbit is ``x + i y = W_f e^{i psi} + W_b e^{-i psi}`` with forward ``W_f = (u + i v)/2``
    and backward ``W_b = conj(u - i v)/2``; its semi-axes are ``|W_f| + |W_b|`` and
    ``| |W_f| - |W_b| |``.

    >>> major, minor = orbit_axes(np.array([1.0 + 0j]), np.array([-1j]))  # a circle of radius 1
    >>> float(major[0]), float(minor[0])
    (1.0, 1.0)
    """
    forward, backward = 0.5 * np.abs(u + 1j * v), 0.5 * np.abs(u - 1j * v)
    return forward + backward, np.abs(forward - backward)


def translation_axes(x: np.ndarray) -> np.ndarray:
    """Major semi-axis (m) of every node's 1X orbit from complex amplitudes ``x`` (..., n_dofs)."""
    return orbit_axes(nodal(x, U), nodal(x, V))[0]


def tracked_1x(t: np.ndarray, angle: np.ndarray, x: np.ndarray, at: float, revolutions: float = 8.0) -> np.ndarray:
    """Complex 1X amplitude ``X`` of ``x = Re(X e^{i psi})`` at time ``at`` (s) of a run-up (order tracking).

    Least squares over ``revolutions`` of the spin either side of ``at`` with an amplitude that
    varies linearly in time: ``x = Re((X + X' tau) e^{i psi}) + c + c' tau``, ``tau = t - at``.
    ``t`` (samples,) s, ``angle`` (samples,) rad, ``x`` (samples, ...) columns fitted at once.
    """
    centre = np.interp(at, t, angle)
    inside = np.abs(angle - centre) <= 2.0 * np.pi * revolutions
    tau, psi = t[inside] - at, angle[inside]
    c, s = np.cos(psi), np.sin(psi)
    design = np.column_stack([c, -s, tau * c, -tau * s, np.ones_like(tau), tau])
    coefficients = np.linalg.lstsq(design, x[inside].reshape(tau.size, -1), rcond=None)[0]
    return (coefficients[0] + 1j * coefficients[1]).reshape(x.shape[1:])


BANDED_RATIO = 8  # a model with n_dofs > 8 x its bandwidth is solved as a banded system, speed by speed


def bandwidth(*matrices: np.ndarray) -> int:
    """Largest ``|i - j|`` of a nonzero entry of any of the square ``matrices`` (FE order: a few nodes' DOFs)."""
    rows, cols = np.nonzero(np.any([m != 0 for m in matrices], axis=0))
    return int(np.max(np.abs(rows - cols), initial=0))


def _banded(matrix: np.ndarray, width: int) -> np.ndarray:
    """``matrix`` in LAPACK band storage for ``width`` sub- and super-diagonals: ``ab[width + i - j, j]``."""
    n = matrix.shape[-1]
    band = np.zeros(matrix.shape[:-2] + (2 * width + 1, n), dtype=matrix.dtype)
    for offset in range(-width, width + 1):
        band[..., width - offset, max(offset, 0) : n + min(offset, 0)] = np.diagonal(matrix, offset, -2, -1)
    return band


def response_function(model: RotorModel, basis: np.ndarray | None = None):
    """``X(speeds)``: :func:`steady_response` with the operators assembled once, for many small solves.

    ``Z(W) = K + i W C + W^2 (i G - M)``; with ``basis`` (n_dofs, r) the Galerkin projection on it.
    The finite-element matrices are banded (neighbouring nodes couple), so a large model is solved
    in band storage, ``O(n b^2)`` per speed instead of ``O(n^3)`` (``scipy.linalg.solve_banded``).
    Bearing coefficient tables add ``(1 - w) (dK_i + i W dC_i) + w (dK_{i+1} + i W dC_{i+1})``
    (``RotorModel.bearing_changes``), interpolated at each speed.
    """
    project = (lambda a: a) if basis is None else (lambda a: basis.T @ a @ basis)
    stiffness, damping = project(model.stiffness).astype(complex), 1j * project(model.damping)
    if model.rotating_damping is not None:  # Z gains -W C_r J (docs/model.md, sect. 14)
        damping = damping - project(model.rotating_circulatory)
    quadratic = project(1j * model.gyroscopic - model.linear_mass())
    force = unbalance_vector(model) if basis is None else unbalance_vector(model) @ basis
    tabulated = model.bearings.tabulated
    changes = [np.array([project(m) for m in table]) for table in model.bearing_changes()] if tabulated else []
    width = bandwidth(stiffness, damping, quadratic, *(m for table in changes for m in table))
    banded = BANDED_RATIO * width < stiffness.shape[0]
    if banded:
        import scipy.linalg

        bands = [_banded(m, width) for m in (stiffness, damping, quadratic)]
        changes = [_banded(table, width) for table in changes]
    else:
        bands = [stiffness, damping, quadratic]

    def operator(w: np.ndarray) -> np.ndarray:
        z = bands[0] + w[:, None, None] * (bands[1] + w[:, None, None] * bands[2])
        if tabulated:
            i, t = interpolation_weights(model.bearings.speeds, w)
            t = t[:, None, None]
            dk, dc = changes
            jw = 1j * w[:, None, None]
            z = z + (1.0 - t) * (dk[i] + jw * dc[i]) + t * (dk[i + 1] + jw * dc[i + 1])
        return z

    if banded:

        def solve(w: np.ndarray) -> np.ndarray:
            return np.array([scipy.linalg.solve_banded((width, width), zk, force, check_finite=False)
                             for zk in operator(w)])

    else:

        def solve(w: np.ndarray) -> np.ndarray:
            z = operator(w)
            return np.linalg.solve(z, np.broadcast_to(force, z.shape[:2])[..., None])[..., 0]

    def response(speeds) -> np.ndarray:
        w = np.asarray(speeds, dtype=float)
        x = solve(w).reshape(w.size, -1)
        return w[:, None] ** 2 * (x if basis is None else x @ basis.T)

    return response


def resistive_torque(model: RotorModel, speeds: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``T_res = W/2 X^H C X + 1/2 Im(X^H K_skew X)`` (N m) of the steady whirls ``x`` (n_speeds, n_dofs) m.

    ``C`` holds the bearings and the stationary shaft damping; the rotating damping ``C_r`` takes
    ``W/2 (X + iJX)^H C_r (X + iJX)``: only the backward part ``(X + iJX)/2`` of the orbit moves in the
    rotating frame (docs/model.md, sect. 14), so a circular forward whirl costs it nothing.
    """
    speeds = np.asarray(speeds, dtype=float)
    if model.rotating_damping is not None:
        rotating = model.rotating_damping
        relative = x + 1j * x @ spin_generator(model.n_dofs).T  # X + i J X: twice the backward part
        fixed = resistive_torque(replace(model, damping=model.damping - rotating, rotating_damping=None), speeds, x)
        return fixed + 0.5 * speeds * np.einsum("si,ij,sj->s", np.conj(relative), rotating, relative).real
    if model.bearings.tabulated:  # the bearing coefficients at each speed
        stiffness, damping = model.stiffness_and_damping_at(speeds)
        skew = 0.5 * (stiffness - np.swapaxes(stiffness, 1, 2))
        damped = np.einsum("si,sij,sj->s", np.conj(x), damping, x).real
        circulatory = np.einsum("si,sij,sj->s", np.conj(x), skew, x).imag
        return 0.5 * speeds * damped + 0.5 * circulatory
    skew = 0.5 * (model.stiffness - model.stiffness.T)
    damped = np.einsum("si,ij,sj->s", np.conj(x), model.damping, x).real
    circulatory = np.einsum("si,ij,sj->s", np.conj(x), skew, x).imag
    return 0.5 * speeds * damped + 0.5 * circulatory
