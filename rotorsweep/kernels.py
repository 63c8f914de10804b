"""Compiled (numba) kernels of the run-up right-hand side.

``RotorDynamics.mass_and_forces`` is the readable numpy statement of Lagrange's equations
(docs/model.md, sect. 6); ``equations_of_motion`` below evaluates the same sums point by
point in one compiled call, which is what makes a 30 s run-up take seconds instead of
minutes (docs/performance.md).  ``tests/test_dynamics.py`` checks that both agree to
rounding.  ``unbalance_kinematics`` is the single implementation of the exact point-mass
kinematics of eqs 9-10, used by both paths and by the energy ledger.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit


class KernelOperators(NamedTuple):
    """The operators of one reduced rotor, by name, as ``equations_of_motion`` takes them.

    Built by ``RotorDynamics.kernel_operators`` and passed unpacked: numba types a named tuple
    on every call through its slow path, loose arrays through its fast one (docs/performance.md).
    """

    order: int
    fields: np.ndarray  # (2 p, r + 1) theta rows over phi rows at the inertia points
    polar: np.ndarray  # (p,) J_p weights (kg m^2)
    inertia_outer: np.ndarray  # (p, r (r + 1) / 2) upper triangle of (J_p - J_t)_k phi_k phi_k'
    polar_minus_transverse: np.ndarray  # (p,) J_p - J_t (kg m^2)
    axial: np.ndarray  # (p,) EA weights (N m)
    mass_constant: np.ndarray  # (r + 1, r + 1)
    linear: np.ndarray  # (r + 1, 2 r + 2): (q, q_d) -> K eta + C eta_d
    damping: np.ndarray  # (r, r)
    circulatory: np.ndarray  # (r, r)
    unbalance_map: np.ndarray  # (n_u, 5, r + 1)
    unbalance_mass: np.ndarray  # (n_u,) kg
    unbalance_eccentricity: np.ndarray  # (n_u,) m
    unbalance_angle: np.ndarray  # (n_u,) rad
    bearing_speeds: np.ndarray  # (m,) rad/s table speeds of the bearing coefficients; empty: constant
    bearing_linear: np.ndarray  # (m, r + 1, 2 r + 2) change of linear from rest at each table speed
    bearing_damping: np.ndarray  # (m, r, r) ... of damping
    bearing_circulatory: np.ndarray  # (m, r, r) ... of circulatory


@njit(cache=True)
def unbalance_kinematics(phi, theta, angle, phid, thetad, psid, eccentricity):
    """Jacobian ``J`` (3 x 5, on ``u, v, phi, theta, psi``) and convective acceleration of a point mass.

    The mass sits at ``r_u = (u, v, 0) + eps d`` with ``d = R_x(phi) R_y(theta) R_z(angle) e_x``
    (eqs 9-10, ``angle = psi + alpha``).  With ``omega = phi_d a1 + theta_d a2 + psi_d a3``
    (``a1 = e_x``, ``a2 = R_x e_y``, ``a3 = R_x R_y e_z``) the velocity is
    ``u_d e_x + v_d e_y + eps omega x d``, so ``J = [e_x, e_y, eps a1 x d, eps a2 x d, eps a3 x d]``
    and ``r_u_dd = J q_dd + a_conv`` with
    ``a_conv = eps [(phi_d theta_d a1 x a2 + psi_d (phi_d a1 x a3 + theta_d a2 x a3)) x d
    + omega (omega . d) - d |omega|^2]``.
    """
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    c, s = math.cos(angle), math.sin(angle)
    dx, dy, dz = ct * c, cf * s + sf * st * c, sf * s - cf * st * c
    a3x, a3y, a3z = st, -sf * ct, cf * ct
    wx, wy, wz = phid + psid * a3x, thetad * cf + psid * a3y, thetad * sf + psid * a3z
    # a1 x a2 = (0, -sf, cf); a1 x a3 = (0, -cf ct, -sf ct); a2 x a3 = (ct, sf st, -cf st)
    pt, pp, tp = phid * thetad, psid * phid, psid * thetad
    ex, ey, ez = tp * ct, -pt * sf - pp * cf * ct + tp * sf * st, pt * cf - pp * sf * ct - tp * cf * st
    w_dot_d = wx * dx + wy * dy + wz * dz
    w_sq = wx * wx + wy * wy + wz * wz
    conv = np.empty(3)
    conv[0] = eccentricity * (ey * dz - ez * dy + wx * w_dot_d - dx * w_sq)
    conv[1] = eccentricity * (ez * dx - ex * dz + wy * w_dot_d - dy * w_sq)
    conv[2] = eccentricity * (ex * dy - ey * dx + wz * w_dot_d - dz * w_sq)
    jac = np.zeros((3, 5))
    jac[0, 0] = 1.0
    jac[1, 1] = 1.0
    jac[1, 2], jac[2, 2] = -eccentricity * dz, eccentricity * dy  # a1 x d
    jac[0, 3] = eccentricity * (cf * dz - sf * dy)  # a2 x d
    jac[1, 3] = eccentricity * sf * dx
    jac[2, 3] = -eccentricity * cf * dx
    jac[0, 4] = eccentricity * (a3y * dz - a3z * dy)  # a3 x d
    jac[1, 4] = eccentricity * (a3z * dx - a3x * dz)
    jac[2, 4] = eccentricity * (a3x * dy - a3y * dx)
    return jac, conv


@njit(cache=True)
def add_unbalances(m, f, q, qd, unbalance_map, mass, eccentricity, angle):
    """``M += m_u (J L)'(J L)`` and ``f -= m_u (J L)' a_conv`` for every unbalance (in place).

    ``unbalance_map[i]`` (5 x n) picks ``(u, v, phi, theta, psi)`` of unbalance ``i`` out of ``q``.
    """
    n = q.size
    local = np.empty(5)
    locald = np.empty(5)
    jl = np.empty((3, n))
    for i in range(mass.size):
        lmap = unbalance_map[i]
        for a in range(5):
            s = sd = 0.0
            for b in range(n):
                s += lmap[a, b] * q[b]
                sd += lmap[a, b] * qd[b]
            local[a] = s
            locald[a] = sd
        jac, conv = unbalance_kinematics(
            local[2], local[3], local[4] + angle[i], locald[2], locald[3], locald[4], eccentricity[i]
        )
        for c in range(3):  # jl = J L: the Jacobian on q
            for b in range(n):
                s = 0.0
                for a in range(5):
                    s += jac[c, a] * lmap[a, b]
                jl[c, b] = s
        mu = mass[i]
        for a in range(n):
            f[a] -= mu * (jl[0, a] * conv[0] + jl[1, a] * conv[1] + jl[2, a] * conv[2])
            for b in range(n):
                m[a, b] += mu * (jl[0, a] * jl[0, b] + jl[1, a] * jl[1, b] + jl[2, a] * jl[2, b])


@njit(cache=True)
def unbalance_kinetic_energy(q, qd, unbalance_map, mass, eccentricity, angle):
    """``1/2 sum_u m_u |J q_d|^2`` (J) for states in columns ``(n, samples)``."""
    out = np.zeros(q.shape[1])
    for k in range(q.shape[1]):
        qk = np.ascontiguousarray(q[:, k])
        qdk = np.ascontiguousarray(qd[:, k])
        for i in range(mass.size):
            local = unbalance_map[i] @ qk
            locald = unbalance_map[i] @ qdk
            jac, _ = unbalance_kinematics(
                local[2], local[3], local[4] + angle[i], locald[2], locald[3], locald[4], eccentricity[i]
            )
            v = jac @ locald
            out[k] += 0.5 * mass[i] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return out


@njit(cache=True)
def solve_spd(a, b, n):
    """Solve ``a[:n, :n] x = b[:n]`` for a symmetric positive definite matrix, in place.

    Cholesky factor ``a = L L'`` overwrites the upper triangle and diagonal of ``a[:n, :n]``
    (stored as ``L'``), leaving the strict lower triangle intact; ``b[:n]`` becomes ``x``.
    A matrix that is not positive definite fills ``b`` with NaN (the step is rejected).
    """
    for j in range(n):
        d = a[j, j]
        for k in range(j):
            d -= a[k, j] * a[k, j]
        if not d > 0.0:
            b[:n] = np.nan
            return
        d = math.sqrt(d)
        a[j, j] = d
        for i in range(j + 1, n):
            s = a[j, i]
            for k in range(j):
                s -= a[k, j] * a[k, i]
            a[j, i] = s / d
    for i in range(n):  # L y = b
        s = b[i]
        for k in range(i):
            s -= a[k, i] * b[k]
        b[i] = s / a[i, i]
    for i in range(n - 1, -1, -1):  # L' x = y
        s = b[i]
        for k in range(i + 1, n):
            s -= a[i, k] * b[k]
        b[i] = s / a[i, i]


@njit(cache=True)
def _table_cell(speeds, speed):
    """Cell ``i``, weight ``w`` and ``1/(s_{i+1} - s_i)`` of linear interpolation at ``speed`` in ``speeds``.

    Outside the table the end values hold: ``w`` is 0 or 1 and the rate (the derivative's factor) is 0.
    """
    last = speeds.size - 1
    if speed <= speeds[0]:
        return 0, 0.0, 0.0
    if speed >= speeds[last]:
        return last - 1, 1.0, 0.0
    i = np.searchsorted(speeds, speed, side="right") - 1
    step = speeds[i + 1] - speeds[i]
    return i, (speed - speeds[i]) / step, 1.0 / step


@njit(cache=True)
def _add_bearing_change(f, y, lower, upper, low, weight):
    """``f[:r] -= ((1 - w) dL_i + w dL_{i+1}) y``: the bearing operators' change from rest at this speed."""
    for i in range(lower.shape[0] - 1):
        acc = 0.0
        for j in range(lower.shape[1]):
            acc += (low * lower[i, j] + weight * upper[i, j]) * y[j]
        f[i] -= acc


@njit(cache=True)
def _bearing_change_power(q, qd, psidd, lower_c, upper_c, lower_k, upper_k, lower, upper, low, weight, rate):
    """Dissipated power of the bearings' change from rest: ``eta_d' (dC eta_d + dK_skew eta)`` at the
    interpolated speed, minus ``1/2 eta' (dK_s/dpsi_d) eta psi_dd`` (``rate = 1/(s_{i+1} - s_i)``)."""
    r = lower_c.shape[0]
    power = parametric = 0.0
    for i in range(r):
        row = 0.0
        for j in range(r):
            row += (low * lower_c[i, j] + weight * upper_c[i, j]) * qd[j]
            row += (low * lower_k[i, j] + weight * upper_k[i, j]) * q[j]
            parametric += q[i] * (upper[i, j] - lower[i, j]) * q[j]  # eta' dK eta = eta' dK_s eta
        power += qd[i] * row
    return power - 0.5 * rate * parametric * psidd


@njit(cache=True, fastmath={"reassoc", "contract"})
def equations_of_motion(
    y, drive_torque, prescribed_acceleration, load, order,
    fields, polar, inertia_outer, polar_minus_transverse, axial, mass_constant, linear, damping, circulatory,
    unbalance_map, unbalance_mass, unbalance_eccentricity, unbalance_angle,
    bearing_speeds, bearing_linear, bearing_damping, bearing_circulatory,
):
    """First-order right-hand side ``y_d`` of the run-up (same sums as ``RotorDynamics.mass_and_forces``).

    ``y = (q, q_d, W_drive, W_load, W_diss)``.  With ``prescribed_acceleration`` NaN the spin is
    free and ``drive_torque`` drives it against the ``load`` torque (N m, positive against a
    forward spin); otherwise ``psi_dd`` is prescribed and the drive torque is the reaction of the
    spin equation.  ``inertia_outer[k]`` is the upper triangle, row by
    row, of ``(J_p - J_t)_k phi_k phi_k'`` (``phi_k``: the phi row of ``fields`` at point ``k``),
    so the 4th-order inertia ``sum_k (J_p - J_t)_k theta_k^2 phi_k phi_k'`` is one contiguous sum.
    The arguments after ``load`` are the fields of ``KernelOperators``, in its order and by its
    names (``kernel(y, T, a, T_load, *operators)``; a test holds the two lists equal).
    With bearing tables (``bearing_speeds`` not empty) ``linear``, ``damping`` and ``circulatory``
    are interpolated at ``psi_d`` between the two table speeds around it (held outside), and the
    dissipated power gains ``-1/2 eta' (dK_s/dpsi_d) eta psi_dd`` (docs/model.md, sect. 12).
    """
    n = mass_constant.shape[0]
    r = n - 1
    p = polar.size
    q = y[:n]
    qd = y[n : 2 * n]
    psid = qd[r]
    m = mass_constant.copy()
    f = np.zeros(n)
    packed = np.zeros(inertia_outer.shape[1])
    spin = 0.0
    for k in range(p):
        th = ph = thd = phd = 0.0
        for j in range(r):
            ft, fp = fields[k, j], fields[p + k, j]
            th += ft * q[j]
            ph += fp * q[j]
            thd += ft * qd[j]
            phd += fp * qd[j]
        if order == 2:
            g, gp = th, 1.0
        else:
            g, gp = th - th * th * th / 6.0, 1.0 - 0.5 * th * th
        jpg = polar[k] * gp
        a = psid * jpg * thd
        b = -psid * jpg * phd
        spin -= jpg * thd * phd
        coupling = polar[k] * g
        for i in range(r):
            m[i, r] += fields[p + k, i] * coupling
        if order == 4:
            dj = polar_minus_transverse[k]
            h = th * th
            for i in range(packed.size):  # contiguous, vectorised: the costliest sum of the kernel
                packed[i] += h * inertia_outer[k, i]
            s = 0.5 * axial[k] * (th * th + ph * ph)
            a += 2.0 * dj * th * thd * phd + s * ph
            b += -dj * th * phd * phd + s * th
        for i in range(r):
            f[i] -= fields[k, i] * b + fields[p + k, i] * a
    if order == 4:  # upper triangle only: solve_spd reads no more
        idx = 0
        for i in range(r):
            for j in range(i, r):
                m[i, j] += packed[idx]
                idx += 1
    tabulated = bearing_speeds.size > 0
    low = weight = rate = 0.0
    cell = 0
    if tabulated:
        cell, weight, rate = _table_cell(bearing_speeds, psid)
        low = 1.0 - weight
    for i in range(r):
        m[r, i] = m[i, r]
        acc = 0.0
        for j in range(2 * n):
            acc += linear[i, j] * y[j]
        f[i] -= acc
    if tabulated:
        _add_bearing_change(f, y, bearing_linear[cell], bearing_linear[cell + 1], low, weight)
    f[r] = spin
    if unbalance_mass.size:
        add_unbalances(m, f, q, qd, unbalance_map, unbalance_mass, unbalance_eccentricity, unbalance_angle)

    out = np.zeros(y.size)  # entries past the work integrals belong to the drive's states
    if not (np.all(np.isfinite(m)) and np.all(np.isfinite(f))):
        out[:] = np.nan  # an overflowing trial step: solve_ivp rejects it and shrinks the step
        return out
    qdd = np.empty(n)
    if math.isnan(prescribed_acceleration):
        f[r] += drive_torque - load
        qdd[:] = f
        solve_spd(m, qdd, n)
        torque = drive_torque
    else:
        for i in range(r):
            qdd[i] = f[i] - m[i, r] * prescribed_acceleration
        solve_spd(m, qdd, r)
        qdd[r] = prescribed_acceleration
        torque = load - f[r]
        for j in range(n):
            torque += m[r, j] * qdd[j]  # the lower triangle of m is intact
    dissipated = 0.0
    for i in range(r):
        row = 0.0
        for j in range(r):
            row += damping[i, j] * qd[j] + circulatory[i, j] * q[j]
        dissipated += qd[i] * row
    if tabulated:
        dissipated += _bearing_change_power(
            q, qd, qdd[r], bearing_damping[cell], bearing_damping[cell + 1], bearing_circulatory[cell],
            bearing_circulatory[cell + 1], bearing_linear[cell], bearing_linear[cell + 1], low, weight, rate,
        )
    out[:n] = qd
    out[n : 2 * n] = qdd
    out[2 * n] = torque * psid
    out[2 * n + 1] = load * psid
    out[2 * n + 2] = dissipated
    return out
