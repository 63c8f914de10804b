"""The equations of motion against independent truths: the paper's kinematics and energies, Lagrange's
equations by finite differences, and the compiled kernel against its numpy reference.

docs/verification.md lists what each test checks, its truth, tolerance and measured numbers."""

from __future__ import annotations

import numpy as np
import pytest

from checks import (
    RNG_SEED,
    TERMS,
    isolate,
    lagrange_error,
    mutation_errors,
    random_rotor_state,
)
from rotors import small_rotor
from rotorsweep.analysis.dynamics import reduce
from rotorsweep.analysis.kernels import unbalance_kinematics
from rotorsweep.analysis.reduction import modal_basis
from rotorsweep.analysis.transient import HELD, RunupProblem
from rotorsweep.rotor.drive import (
    ConstantTorque,
    ControlledSpeed,
    InductionMotor,
    Motor,
    PrescribedSpeed,
    SoftStart,
    SpinLoad,
    TorqueCurve,
)
from rotorsweep.rotor.fem import PHI, THETA, U, V, dof

# --- the paper's rotations (eq 3) and the unbalance position (eqs 9-10), written out ----------


def r_psi(a):
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return np.array([[c, s, zero], [-s, c, zero], [zero, zero, one]])


def r_theta(a):
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return np.array([[c, zero, -s], [zero, one, zero], [s, zero, c]])


def r_phi(a):
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return np.array([[one, zero, zero], [zero, c, s], [zero, -s, c]])


def unbalance_position(q, alpha, eps):
    """``r_u = r_c + R_phi' R_theta' R_psi' e_eps`` (eq 9) at ``q = (u, v, phi, theta, psi)``, ``w = 0``.

    Works for real and complex ``q`` (complex-step derivatives).
    """
    u, v, phi, theta, psi = q
    e_eps = np.array([eps * np.cos(alpha), eps * np.sin(alpha), 0.0])  # eq 10
    rotation = r_phi(phi).T @ r_theta(theta).T @ r_psi(psi).T
    return np.array([u, v, 0.0 * u]) + rotation @ e_eps


def random_unbalance_state(rng):
    q = np.concatenate([rng.normal(0, 1e-3, 2), rng.uniform(-0.4, 0.4, 2), rng.uniform(0, 2 * np.pi, 1)])
    qd = np.concatenate([rng.normal(0, 0.5, 2), rng.normal(0, 5.0, 2), rng.uniform(50, 500, 1)])
    return q, qd, rng.uniform(-np.pi, np.pi), rng.uniform(0.005, 0.05)


def test_unbalance_kinematics_equal_finite_differences_of_eqs_9_10():
    """J = d r_u / d q and a_conv = d^2 r_u / dq dq [q_d, q_d] by central differences, 20 random states.

    Jacobian: steps of 1e-6 (truncation 1e-12, rounding 1e-10 relative).  Convective acceleration:
    second difference along q_d with h |q_d| = 1e-3, Richardson-extrapolated (error ~1e-12).
    """
    rng = np.random.default_rng(RNG_SEED)
    worst_j = worst_a = 0.0
    for _ in range(20):
        q, qd, alpha, eps = random_unbalance_state(rng)
        jac, conv = unbalance_kinematics(q[2], q[3], q[4] + alpha, qd[2], qd[3], qd[4], eps)
        h = 1e-6
        fd_jac = np.column_stack(
            [(unbalance_position(q + h * e, alpha, eps) - unbalance_position(q - h * e, alpha, eps)) / (2 * h)
             for e in np.eye(5)]
        )

        def second(step):
            return (unbalance_position(q + step * qd, alpha, eps) - 2 * unbalance_position(q, alpha, eps)
                    + unbalance_position(q - step * qd, alpha, eps)) / step**2

        step = 1e-3 / np.linalg.norm(qd)
        fd_conv = (4 * second(step / 2) - second(step)) / 3
        worst_j = max(worst_j, np.max(np.abs(jac - fd_jac)) / eps)
        worst_a = max(worst_a, np.max(np.abs(conv - fd_conv)) / np.linalg.norm(fd_conv))
    print(f"measured: kinematics max |J - J_fd|/eps = {worst_j:.1e}, |a - a_fd|/|a| = {worst_a:.1e}")
    assert worst_j < 1e-8
    assert worst_a < 1e-7


def test_unbalance_kinematics_reduce_to_the_rigid_spin_at_zero_tilt():
    """phi = theta = 0: the mass runs on a circle, r = eps (cos, sin)(psi + alpha), a = -psi_d^2 r."""
    psi, psid, eps = 0.7, 300.0, 0.025
    jac, conv = unbalance_kinematics(0.0, 0.0, psi, 0.0, 0.0, psid, eps)
    np.testing.assert_allclose(jac[:, 4], eps * np.array([-np.sin(psi), np.cos(psi), 0.0]), atol=1e-15)
    np.testing.assert_allclose(conv, -eps * psid**2 * np.array([np.cos(psi), np.sin(psi), 0.0]), atol=1e-9)




# --- energies against the untruncated paper energies ------------------------------------------


def exact_energies(case, model, x, xd, psi, psid):
    """Kinetic and potential energy of eqs 12-16 and 20 without truncation (one state).

    Rotation per inertia point from eq 1 with the paper's matrices (no expansion), translational
    energy of the shaft, disks and unbalance masses (velocity of eq 9 by complex step), bending and
    membrane strain energy of eq 20 (exact given the von Karman strain of eq 19), bearing springs.
    """
    p = model.points
    th, ph, thd, phd = p.theta @ x, p.phi @ x, p.theta @ xd, p.phi @ xd
    kinetic = 0.5 * np.sum(p.mass * ((p.u @ xd) ** 2 + (p.v @ xd) ** 2))
    for k in range(th.size):
        omega = r_psi(psi) @ (r_theta(th[k]) @ np.array([phd[k], 0, 0]) + np.array([0, thd[k], 0]))
        omega = omega + np.array([0, 0, psid])
        kinetic += 0.5 * (p.transverse[k] * (omega[0] ** 2 + omega[1] ** 2) + p.polar[k] * omega[2] ** 2)
    for node, mu, eps, alpha in zip(model.unbalances.node, model.unbalances.mass, model.unbalances.eccentricity,
                                    model.unbalances.angle):
        q = np.array([x[dof(node, U)], x[dof(node, V)], x[dof(node, PHI)], x[dof(node, THETA)], psi])
        qd = np.array([xd[dof(node, U)], xd[dof(node, V)], xd[dof(node, PHI)], xd[dof(node, THETA)], psid])
        velocity = np.imag(unbalance_position(q + 1e-30j * qd, alpha, eps)) / 1e-30
        kinetic += 0.5 * mu * velocity @ velocity
    potential = 0.5 * np.sum(p.bending * ((p.dtheta @ x) ** 2 + (p.dphi @ x) ** 2))
    potential += np.sum(p.axial / 8.0 * (th**2 + ph**2) ** 2)
    for b, node in zip(case["bearing"], model.mesh.bearing_nodes):
        k = np.array([[b["kxx"], b.get("kxy", 0.0)], [b.get("kyx", 0.0), b["kyy"]]])
        w = x[[dof(node, U), dof(node, V)]]
        potential += 0.5 * w @ (0.5 * (k + k.T)) @ w
    return kinetic, potential


@pytest.mark.parametrize("order, power", [(2, 4), (4, 6)])
def test_energies_are_the_paper_energies_truncated_at_the_model_order(order, power):
    """``energies`` minus the untruncated energies scales like amplitude^(order + 2).

    States ``a (x, x_d)`` with fixed spin; halving ``a`` divides the difference by 2^power
    (16 at order 2, 64 at order 4) within 5 %, so every term up to the model order is the
    paper's.  The order-4 strain energy (eq 21) is exact: equal to rounding.
    """
    case, model = small_rotor(order)
    dyn = reduce(model, modal_basis(model, None))
    rng = np.random.default_rng(RNG_SEED + order)
    x0 = rng.normal(size=model.n_dofs)
    x0 *= 0.04 / np.max(np.abs(model.points.theta @ x0))  # largest slope 0.04 rad at a = 1
    xd0 = 300.0 * rng.normal(size=model.n_dofs) * np.max(np.abs(x0))
    psi, psid = 1.1, 80.0
    differences = []
    for a in (1.0, 0.5):
        x, xd = a * x0, a * xd0
        q, qd = np.append(x, psi)[:, None], np.append(xd, psid)[:, None]
        kinetic, potential = (float(e[0]) for e in dyn.energies(q, qd))
        exact_t, exact_u = exact_energies(case, model, x, xd, psi, psid)
        differences.append((kinetic - exact_t, potential - exact_u, exact_u))
    ratio_t = differences[0][0] / differences[1][0]
    print(f"measured: order {order} energy truncation: T ratio {ratio_t:.3f} (expected {2**power})")
    assert ratio_t == pytest.approx(2**power, rel=0.05)
    if order == 4:
        assert abs(differences[0][1]) < 1e-12 * differences[0][2]
    else:
        assert differences[0][1] / differences[1][1] == pytest.approx(16, rel=1e-6)












# --- Lagrange's equations (eq 31) of those energies -------------------------------------------


LAGRANGE_CASES = [(order, terms) for order in (2, 4) for terms in TERMS
                  if order == 4 or terms == TERMS[0] or not {"axial", "rotary"} & set(terms)]


@pytest.mark.parametrize("order, terms", LAGRANGE_CASES, ids=[f"{o}-{'+'.join(t)}" for o, t in LAGRANGE_CASES])
@pytest.mark.parametrize("basis", ["full", "modal"])
def test_equations_of_motion_are_lagranges_equations_of_the_energies(order, basis, terms):
    """``mass_and_forces`` against eq 31 applied by finite differences to ``energies``.

    Rotor with a disk, two unbalances, anisotropic and cross-coupled bearings and dampers; each
    family of terms also on its own (``isolate``) so that a small term cannot hide behind the
    bending forces; 3 random states with rotations up to 0.02 rad and spin 200 rad/s.
    """
    case, model = small_rotor(order, kxy=2e4, damping=30.0)
    dyn = isolate(reduce(model, modal_basis(model, None if basis == "full" else 3000.0)), terms)
    worst_m, worst_f = lagrange_error(dyn, np.random.default_rng(RNG_SEED + 7 * order))
    print(f"measured: Lagrange check order {order} {basis} {'+'.join(terms)}: mass {worst_m:.1e}, forces {worst_f:.1e}")
    assert worst_m < 1e-10
    assert worst_f < 1e-8


@pytest.mark.parametrize(
    "term, terms", [("polar_minus_transverse", ("rotary",)), ("axial", ("axial",)), ("polar", ("spin",))]
)
def test_lagrange_check_detects_an_inconsistent_term(term, terms):
    """Mutation: one coefficient x 1.1 in ``mass_and_forces`` only; the check then fails by orders of magnitude."""
    case, model = small_rotor(4)
    dyn = isolate(reduce(model, modal_basis(model, None)), terms)
    good, bad = mutation_errors(dyn, term)
    print(f"measured: Lagrange mutation {term}: consistent {good:.1e}, mutated {bad:.1e}")
    assert good < 1e-8
    assert bad > 1e4 * good and bad > 1e-3


@pytest.mark.parametrize("order", [2, 4])
def test_compiled_kernel_equals_the_numpy_reference(order):
    """``RunupProblem.rhs`` (numba) and the numpy reference agree to rounding for every drive kind and motion."""
    case, model = small_rotor(order, kxy=2e4, damping=30.0)
    dyn = reduce(model, modal_basis(model, 3000.0))
    rng = np.random.default_rng(RNG_SEED + order)
    drives = (ConstantTorque(0.3, 200.0), PrescribedSpeed(200.0, 40.0), Motor(1.0, 500.0, 200.0),
              InductionMotor(300.0, 0.5, 0.2, 200.0), TorqueCurve((0.0, 150.0, 300.0), (0.6, 0.5, 0.1), 200.0),
              SoftStart(ConstantTorque(0.3, 200.0), 0.5),
              ControlledSpeed(200.0, 40.0, 400.0, 0.4, dyn.spin_inertia, 20.0))
    load = SpinLoad(0.05, viscous=1e-4, quadratic=1e-7)
    for drive in drives:
        problem = RunupProblem(dyn, drive, load)
        numpy_twin = RunupProblem(dyn, drive, load, compiled=False)
        for motion, tripped in ((1, False), (-1, False), (HELD, False), (1, True)):
            for _ in range(3):
                q, qd = random_rotor_state(dyn, rng)
                y = np.concatenate([q, qd, rng.normal(size=3 + drive.states)])
                compiled, reference = problem.rhs(motion, tripped)(0.3, y), numpy_twin.rhs(motion, tripped)(0.3, y)
                np.testing.assert_allclose(compiled, reference, rtol=1e-9, atol=1e-9 * np.max(np.abs(reference)))
