"""Material damping of the shaft (rotating and stationary) and the self-excited whirl it drives.

Truths: the damping ratio ``beta_s omega / 2`` of stiffness-proportional damping, the Jeffcott
threshold ``Omega_th = omega_n (1 + c_e / c_i)`` (Kimball), the dissipation function
``D = 1/2 v' C_r v`` of the rotating damper (its forces by finite differences), the energy ledger, and
the steady whirl's dissipation averaged over a revolution.  docs/verification.md, sect. 17, lists the
measured numbers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from checks import ledger_error, random_rotor_state
from rotors import flexible_rotor
from rotorsweep.analysis.dynamics import reduce
from rotorsweep.analysis.harmonic import steady_response
from rotorsweep.analysis.modal import campbell, instability_onset, natural_frequencies
from rotorsweep.analysis.reduction import modal_basis
from rotorsweep.analysis.response import resistive_torque
from rotorsweep.analysis.transient import RunupProblem
from rotorsweep.rotor.case import case_from_dict, case_hash
from rotorsweep.rotor.drive import ConstantTorque, PrescribedSpeed, SpinLoad
from rotorsweep.rotor.model import build_model, spin_generator
from rotorsweep.simulation.runup import run_case

STEEL = {"density": 7850.0, "youngs_modulus": 2.1e11}
RIGID = 1e12  # N/m: rigid supports, 1.6e6 times stiffer than the shaft of the Jeffcott rotor below


def pinned_shaft(beta_s: float = 0.0, beta_r: float = 0.0, elements: int = 8) -> dict:
    """A uniform steel shaft (1 m, r = 20 mm) on rigid supports: pinned-pinned, no disk."""
    return {
        "material": dict(STEEL),
        "shaft": {"length": 1.0, "radius": 0.02, "elements": elements, "stationary_damping": beta_s,
                  "rotating_damping": beta_r},
        "bearing": [{"node": 1, "kxx": RIGID, "kyy": RIGID}, {"node": elements + 1, "kxx": RIGID, "kyy": RIGID}],
        "unbalance": [{"node": 2, "mass": 1e-3, "eccentricity": 0.01}],
        "drive": {"kind": "speed", "initial_speed": 100.0},
        "run": {"duration": 0.1},
    }


JEFFCOTT_LENGTH, JEFFCOTT_RADIUS, JEFFCOTT_DISK = 0.5, 0.01, 5.0  # m, m, kg
JEFFCOTT_STIFFNESS = 48 * STEEL["youngs_modulus"] * math.pi * JEFFCOTT_RADIUS**4 / 4 / JEFFCOTT_LENGTH**3  # N/m


def jeffcott_rotor(beta_r: float, external: float, beta_s: float = 0.0, drive: dict | None = None,
                   run: dict | None = None) -> dict:
    """The flexible Jeffcott rotor: a 5 kg central disk on a nearly massless steel shaft (rho = 10 kg/m^3,
    shaft mass 3e-4 of the disk) between rigid supports, with a damper of ``external`` N s/m at the disk.

    Its first mode is the disk's translation on the shaft's central stiffness ``48 EI / L^3``; the shaft's
    rotating damping is ``c_i = beta_r k`` there and the external one ``c_e = external + beta_s k``.
    """
    return {
        "material": {"density": 10.0, "youngs_modulus": STEEL["youngs_modulus"]},
        "shaft": {"length": JEFFCOTT_LENGTH, "radius": JEFFCOTT_RADIUS, "elements": 4, "rotating_damping": beta_r,
                  "stationary_damping": beta_s},
        "bearing": [{"node": 1, "kxx": RIGID, "kyy": RIGID}, {"node": 5, "kxx": RIGID, "kyy": RIGID},
                    {"node": 3, "kxx": 0.0, "kyy": 0.0, "cxx": external, "cyy": external}],
        "disk": [{"node": 3, "mass": JEFFCOTT_DISK, "polar_inertia": 0.01, "diametral_inertia": 0.005}],
        "unbalance": [{"node": 3, "mass": 1e-2, "eccentricity": 0.01}],
        "drive": drive or {"kind": "speed", "initial_speed": 250.0, "acceleration": 200.0},
        "model": {"order": 2},
        "run": {"duration": 3.0, "output_rate": 2000.0, "atol": 1e-9, "chunk": 0.25, **(run or {})},
    }


# --- the operators ----------------------------------------------------------------------------------


def test_rotating_damping_operators_are_rotation_invariant():
    """``J' J = I``, ``J^2 = -I``, ``J K_shaft = K_shaft J``: so ``C_r J`` is skew, a circulatory stiffness."""
    model = build_model(case_from_dict(pinned_shaft(beta_r=1e-4)))
    j = spin_generator(model.n_dofs)
    cr = model.rotating_damping
    np.testing.assert_array_equal(j.T @ j, np.eye(model.n_dofs))
    np.testing.assert_array_equal(j @ j, -np.eye(model.n_dofs))
    scale = np.abs(cr).max()
    np.testing.assert_allclose(j @ cr, cr @ j, atol=1e-12 * scale)
    np.testing.assert_allclose(model.rotating_circulatory, -model.rotating_circulatory.T, atol=1e-12 * scale)
    undamped = build_model(case_from_dict(pinned_shaft()))
    np.testing.assert_allclose(model.damping - undamped.damping, cr, atol=1e-12 * scale)  # C_r is in C


def test_undamped_shaft_keys_change_nothing():
    """Both keys at 0: no operator, the same damping matrix and the same case hash as before the keys existed."""
    plain = pinned_shaft()
    zero = case_from_dict(plain)
    del plain["shaft"]["stationary_damping"], plain["shaft"]["rotating_damping"]
    assert case_hash(zero) == case_hash(case_from_dict(plain))
    model = build_model(zero)
    assert model.rotating_damping is None
    assert reduce(model, modal_basis(model, 3000.0)).rotating_operators() is None


# --- modes ----------------------------------------------------------------------------------------


def test_stationary_damping_ratio_is_beta_omega_over_two():
    """Rigid supports, ``C = beta_s K``: every mode at rest has ``zeta = beta_s omega_n / 2``, 4 modes, 1e-4."""
    beta = 2e-5
    model = build_model(case_from_dict(pinned_shaft(beta_s=beta)))
    omega = natural_frequencies(model)[:8:2]
    zeta = campbell(model, [0.0], 8).damping_ratio[0, ::2]
    print(f"measured: zeta / (beta omega / 2) - 1 = {zeta / (beta * omega / 2) - 1}")
    np.testing.assert_allclose(zeta, beta * omega / 2, rtol=1e-4)
    assert zeta[-1] > 3 * zeta[0]  # the test sees omega, not a constant


@pytest.mark.parametrize("ratio, how", [(0.5, "damper"), (0.25, "stationary")])
def test_jeffcott_onset_speed_from_modes(ratio, how):
    """``Omega_th = omega_n (1 + c_e/c_i)``, c_e from a damper at the disk or from ``beta_s``: 1e-3 relative.

    ``omega_n`` is the model's first natural frequency at rest, itself ``sqrt(48 EI / (m L^3))`` within 1e-3.
    The unstable mode is the forward whirl at ``omega_n``.
    """
    beta_r = 2e-4
    c_i = beta_r * JEFFCOTT_STIFFNESS
    case = (jeffcott_rotor(beta_r, ratio * c_i) if how == "damper"
            else jeffcott_rotor(beta_r, 0.0, beta_s=ratio * beta_r))
    model = build_model(case_from_dict(case))
    omega_n = natural_frequencies(model)[0]
    mass = JEFFCOTT_DISK + 1e-2
    assert omega_n == pytest.approx(math.sqrt(JEFFCOTT_STIFFNESS / mass), rel=1e-3)
    onset = instability_onset(model, 3000.0)
    print(f"measured: Jeffcott onset ({how}) {onset.speed:.4f} rad/s, closed form {omega_n * (1 + ratio):.4f}, "
          f"relative {onset.speed / (omega_n * (1 + ratio)) - 1:.1e}")
    assert onset.speed == pytest.approx(omega_n * (1 + ratio), rel=1e-3)
    assert onset.whirl == 1
    assert onset.frequency == pytest.approx(omega_n, rel=1e-3)
    assert instability_onset(model, 0.9 * onset.speed) is None  # stable below


def test_no_onset_without_rotating_damping():
    """Stationary damping alone never destabilises: ``instability_onset`` is None up to 3000 rad/s."""
    model = build_model(case_from_dict(jeffcott_rotor(0.0, 50.0, beta_s=2e-4)))
    assert instability_onset(model, 3000.0) is None


# --- the equations of motion ---------------------------------------------------------------------


def test_rotating_damper_forces_are_minus_the_gradient_of_its_dissipation_function():
    """``f(beta_r) - f(0) = -dD/dq_d`` with ``D = 1/2 v' C_r v``, ``v = x_d - psi_d J x`` (central differences)."""
    case = flexible_rotor(elements=4, order=4)
    case["shaft"]["rotating_damping"] = 3e-4
    model = build_model(case_from_dict(case))
    dyn = reduce(model, modal_basis(model, 3000.0))
    plain = reduce(build_model(case_from_dict(flexible_rotor(elements=4, order=4))), dyn.basis)
    j = spin_generator(model.n_dofs)
    r = dyn.size

    def dissipation(q, qd):
        v = dyn.basis @ qd[:r] - qd[-1] * (j @ dyn.basis @ q[:r])
        return 0.5 * v @ model.rotating_damping @ v

    rng = np.random.default_rng(23)
    for _ in range(3):
        q, qd = random_rotor_state(dyn, rng)
        force = dyn.mass_and_forces(q, qd)[1] - plain.mass_and_forces(q, qd)[1]
        h = 1e-6 * np.maximum(np.abs(qd), 1.0)
        gradient = np.array([(dissipation(q, qd + h[i] * e) - dissipation(q, qd - h[i] * e)) / (2 * h[i])
                             for i, e in enumerate(np.eye(qd.size))])
        np.testing.assert_allclose(force, -gradient, rtol=1e-6, atol=1e-7 * np.abs(gradient).max())
        power = dyn.dissipation_power(q, qd) - plain.dissipation_power(q, qd)
        assert power == pytest.approx(2 * dissipation(q, qd), rel=1e-9)


@pytest.mark.parametrize("order, tabulated", [(2, False), (4, False), (4, True)])
def test_compiled_rotating_damping_kernel_equals_the_numpy_reference(order, tabulated):
    """``kernels.equations_with_rotating_damping`` and ``RotorDynamics.mass_and_forces`` agree to rounding."""
    case = flexible_rotor(elements=4, order=order, kxy=2e3)
    case["shaft"] |= {"rotating_damping": 3e-4, "stationary_damping": 1e-4}
    if tabulated:
        case["bearing"][0] |= {"speeds": [0.0, 300.0], "kxx": [1e5, 2e5]}
    model = build_model(case_from_dict(case))
    dyn = reduce(model, modal_basis(model, 3000.0))
    rng = np.random.default_rng(29)
    for drive in (ConstantTorque(0.3, 200.0), PrescribedSpeed(200.0, 40.0)):
        compiled = RunupProblem(dyn, drive, SpinLoad(0.05))
        reference = RunupProblem(dyn, drive, SpinLoad(0.05), compiled=False)
        for _ in range(3):
            q, qd = random_rotor_state(dyn, rng)
            y = np.concatenate([q, qd, rng.normal(size=3)])
            a, b = compiled.rhs(1, False)(0.3, y), reference.rhs(1, False)(0.3, y)
            np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.max(np.abs(b)))


@pytest.mark.parametrize("order", [2, 4])
def test_energy_ledger_closes_with_both_damping_kinds(simulate, order):
    """drive - load - dissipated = Delta(T + U) at every sample within 1e-6 of the drive work and 1e-4 of
    the dissipated energy, with rotating and stationary shaft damping and a torque drive through the first
    critical speed (the rotating damper's torque on the spin is part of the balance)."""
    case = flexible_rotor(elements=4, order=order, damping=5.0, unbalance_mass=2e-2,
                          drive={"kind": "torque", "torque": 0.5, "initial_speed": 120.0, "load_torque": 0.02},
                          run={"duration": 1.0, "rtol": 1e-10, "atol": 1e-12})
    case["shaft"] |= {"rotating_damping": 2e-4, "stationary_damping": 5e-5}
    res = simulate(case)
    e = res.energy
    error = ledger_error(e)
    print(f"measured: ledger order {order}: error/drive {error / np.max(np.abs(e['drive_work'])):.1e}, "
          f"error/dissipated {error / e['dissipated'][-1]:.1e}")
    assert error < 1e-6 * np.max(np.abs(e["drive_work"]))
    assert error < 1e-4 * e["dissipated"][-1]


# --- the steady response ----------------------------------------------------------------------------


@pytest.mark.parametrize("kyy", [1e5, 2e5], ids=["isotropic", "anisotropic"])
def test_resistive_torque_is_the_mean_dissipation_of_the_whirl(kyy):
    """``T_res = <P_diss> / Omega`` of the steady 1X whirl, ``P_diss`` from ``RotorDynamics.dissipation_power``
    at 64 spin angles of a revolution; on isotropic bearings the rotating damping adds nothing (forward
    circular orbit), on anisotropic ones it damps the backward part of the elliptical orbit."""
    case = flexible_rotor(elements=4, kyy=kyy)
    case["shaft"] |= {"rotating_damping": 3e-4, "stationary_damping": 1e-4}
    model = build_model(case_from_dict(case))
    dyn = reduce(model, np.eye(model.n_dofs))
    speed = 250.0
    x = steady_response(model, [speed])
    torque = float(resistive_torque(model, [speed], x)[0])
    angles = 2 * np.pi * np.arange(64) / 64
    power = np.mean([dyn.dissipation_power(np.append(np.real(x[0] * np.exp(1j * a)), a),
                                           np.append(np.real(1j * speed * x[0] * np.exp(1j * a)), speed))
                     for a in angles])
    assert torque == pytest.approx(power / speed, rel=1e-9)
    without = dict(case, shaft={**case["shaft"], "rotating_damping": 0.0})
    model0 = build_model(case_from_dict(without))
    x0 = steady_response(model0, [speed])
    torque0 = float(resistive_torque(model0, [speed], x0)[0])
    print(f"measured: T_res with/without rotating damping, kyy = {kyy:.0e}: {torque:.6e} / {torque0:.6e} N m")
    if kyy == 1e5:
        np.testing.assert_allclose(x, x0, rtol=1e-12, atol=1e-12 * np.abs(x0).max())
        assert torque == pytest.approx(torque0, rel=1e-10)
    else:
        assert torque > torque0 * (1 + 1e-3)


# --- the run meets the whirl --------------------------------------------------------------------


def test_jeffcott_runup_goes_unstable_at_the_threshold(tmp_path):
    """A prescribed run-up at 200 rad/s^2 through the Jeffcott rotor's critical: outcome ``unstable``, the
    whirl forward at ``omega_n`` (1 %), its onset within 1 % of ``Omega_th`` from ``modes``, the run stopped
    before the end of its duration."""
    beta_r = 2e-4
    case = case_from_dict(jeffcott_rotor(beta_r, 0.5 * beta_r * JEFFCOTT_STIFFNESS))
    model = build_model(case)
    onset = instability_onset(model, 3000.0)
    summary = run_case(case, tmp_path / "j.h5")
    found = summary.verdict.instability
    print(f"measured: run-up onset {found.onset_speed:.2f} rad/s, modes {onset.speed:.2f} rad/s "
          f"({found.onset_speed / onset.speed - 1:+.1e}); whirl {found.frequency:.2f} rad/s, stopped at "
          f"{found.speed:.1f} rad/s, t = {found.time:.3f} s")
    assert summary.outcome == "unstable"
    assert summary.verdict.passed.all()  # it passed the critical first
    assert found.sense == 1
    assert found.frequency == pytest.approx(natural_frequencies(model)[0], rel=1e-2)
    assert found.onset_speed == pytest.approx(onset.speed, rel=1e-2)
    assert found.time < 0.9 * case.run.duration
    assert summary.as_json()["instability"]["sense"] == "forward"
