"""Checks shared by the equations-of-motion, energy, axial and gravity tests: Lagrange's equations by
finite differences of ``energies``, random rotor states, isolating force terms, energy drift of a free run."""

from __future__ import annotations

import dataclasses

import numpy as np

from rotorsweep.analysis.transient import RunupProblem, integrate
from rotorsweep.rotor.drive import (
    ConstantTorque,
)

RNG_SEED = 20240611


RNG_SEED = 20240611


def lagrange_by_finite_differences(dyn, q, qd, h=1e-6):
    """``M = d2T/dq_d2`` and ``f = dT/dq - (dM/dt) q_d - dU/dq - C q_d - K_skew eta`` from ``energies`` alone.

    T is exactly quadratic in q_d, so its q_d-derivatives are exact central differences (unit steps);
    q-derivatives are Richardson-extrapolated central differences of step ``h``.
    """
    n = q.size
    eye = np.eye(n)

    def kinetic(qs, qds):
        return dyn.energies(qs, qds)[0]

    def potential(qs):
        return dyn.energies(qs, np.zeros_like(qs))[1]

    def momentum(qs):  # p = M(q) q_d, exact
        plus = kinetic(qs[:, None] + 0 * eye, qd[:, None] + eye)
        minus = kinetic(qs[:, None] + 0 * eye, qd[:, None] - eye)
        return (plus - minus) / 2.0

    cols = [(i, j) for i in range(n) for j in range(n)]
    qq = np.repeat(q[:, None], len(cols), axis=1)

    def shifted(si, sj):
        return qd[:, None] + np.stack([si * eye[i] + sj * eye[j] for i, j in cols], axis=1)

    hess = (kinetic(qq, shifted(1, 1)) - kinetic(qq, shifted(1, -1)) - kinetic(qq, shifted(-1, 1))
            + kinetic(qq, shifted(-1, -1))) / 4.0
    mass = hess.reshape(n, n)

    def gradients(step):  # dT/dq, dU/dq and dp/dt by central differences of ``step``
        qh = np.concatenate([q[:, None] + step * eye, q[:, None] - step * eye], axis=1)
        qdh = np.repeat(qd[:, None], 2 * n, axis=1)
        dt_dq = (kinetic(qh[:, :n], qdh[:, :n]) - kinetic(qh[:, n:], qdh[:, n:])) / (2 * step)
        du_dq = (potential(qh[:, :n]) - potential(qh[:, n:])) / (2 * step)
        dp_dt = (momentum(q + step * qd) - momentum(q - step * qd)) / (2 * step)
        return np.stack([dt_dq, du_dq, dp_dt])

    dt_dq, du_dq, dp_dt = (4 * gradients(h / 2) - gradients(h)) / 3  # Richardson: error O(h^4)
    r = dyn.size
    forces = dt_dq - dp_dt - du_dq
    forces[:r] -= dyn.damping @ qd[:r] + dyn.circulatory @ q[:r]
    return mass, forces


def random_rotor_state(dyn, rng, slope=0.02, spin=200.0):
    """A random ``(q, q_d)`` whose largest rotation is ``slope`` (rad) and rates ~ spin x amplitude."""
    r = dyn.size
    eta = rng.normal(size=r)
    eta *= slope / np.max(np.abs(dyn.fields[:, :r] @ eta))
    etad = spin * rng.normal(size=r) * np.linalg.norm(eta) / np.sqrt(r)
    return np.append(eta, rng.uniform(0, 2 * np.pi)), np.append(etad, spin)


TERMS = [("linear", "axial", "spin", "rotary", "unbalance"), ("linear",), ("axial",), ("spin",), ("rotary",),
         ("unbalance",)]


def isolate(dyn, terms):
    """``dyn`` with only the force terms ``terms`` kept (the others' coefficients set to zero).

    Lagrange consistency holds for any coefficients, so each family of terms can be checked on
    its own, at a tolerance relative to its own size: ``linear`` (bending, bearings, dampers,
    circulatory), ``axial`` (order-4 membrane), ``spin`` (J_p: gyroscopic, with sin(theta) at
    order 4), ``rotary`` (order-4 ``(J_p - J_t) sin^2(theta)`` inertia), ``unbalance``.
    """
    zero = {"mass_constant": 0 * dyn.mass_constant}  # M0 and J_P give no force, only a large T
    if len(terms) == len(TERMS[0]):
        return dyn
    if "rotary" not in terms:
        zero["polar_minus_transverse"] = 0 * dyn.polar_minus_transverse
    if "linear" not in terms:
        zero.update(stiffness=0 * dyn.stiffness, circulatory=0 * dyn.circulatory, damping=0 * dyn.damping,
                    linear=0 * dyn.linear)
    if "axial" not in terms:
        zero["axial"] = 0 * dyn.axial
    if "spin" not in terms:
        zero["polar"] = 0 * dyn.polar
    if "unbalance" not in terms:
        zero["unbalance_mass"] = 0 * dyn.unbalance_mass
    return dataclasses.replace(dyn, **zero)


def lagrange_error(dyn, rng, states=3):
    """Largest relative mismatch of ``mass_and_forces`` with eq 31 applied to ``energies``, over random states."""
    worst_m = worst_f = 0.0
    for _ in range(states):
        q, qd = random_rotor_state(dyn, rng)
        m, f = dyn.mass_and_forces(q, qd)
        m_fd, f_fd = lagrange_by_finite_differences(dyn, q, qd)
        worst_m = max(worst_m, np.max(np.abs(m - m_fd)) / max(np.max(np.abs(m)), 1e-300))  # m = 0: no inertia
        worst_f = max(worst_f, np.max(np.abs(f - f_fd)) / np.max(np.abs(f_fd)))
    return worst_m, worst_f


def mutation_errors(dyn, term):
    """Force errors (relative to the finite-difference truth) of ``dyn`` and of ``dyn`` with ``term`` x 1.1.

    The consistent model must pass the Lagrange check and the mutated one fail it: the check can fail.
    """
    mutated = dataclasses.replace(dyn, **{term: 1.1 * getattr(dyn, term)})
    q, qd = random_rotor_state(dyn, np.random.default_rng(RNG_SEED))
    _, f_fd = lagrange_by_finite_differences(dyn, q, qd)
    scale = np.max(np.abs(f_fd))
    return tuple(float(np.max(np.abs(d.mass_and_forces(q, qd)[1] - f_fd)) / scale) for d in (dyn, mutated))


def conservation_drift(dynamics, equations, duration=1.0):
    """Drift of ``dynamics.energies`` along a free run of ``equations`` (relative to max U), from a deflected state."""
    problem = RunupProblem(equations, ConstantTorque(0.0, 300.0))
    y0 = problem.initial_state()
    x = np.zeros(dynamics.basis.shape[0])
    x[0::4], x[1::4] = 1e-3, -0.5e-3
    y0[: dynamics.size] = np.linalg.lstsq(dynamics.basis, x, rcond=None)[0]
    atol = np.full(problem.size, 1e-14)
    scale = np.max(np.abs(dynamics.basis))
    atol[: dynamics.size] = 1e-13 / scale
    atol[dynamics.size + 1 : 2 * dynamics.size + 1] = 1e-10 / scale
    y = np.hstack([c.y for c in integrate(problem, duration, 200.0, 0.5, 1e-11, atol, "DOP853", y0=y0)])
    q, qd, _ = problem.split(y)
    kinetic, potential = dynamics.energies(q, qd)
    energy = kinetic + potential
    return np.max(np.abs(energy - energy[0])) / np.max(potential)


def ledger_error(energy: dict) -> float:
    """Largest ``|(T + U) - (T + U)_0 - (W_drive - W_load - W_diss)|`` (J) of a run's energy series: the ledger's gap."""
    stored = energy["kinetic"] + energy["potential"] - energy["kinetic"][0] - energy["potential"][0]
    supplied = energy["drive_work"] - energy["load_work"] - energy["dissipated"]
    return float(np.max(np.abs(stored - supplied)))
