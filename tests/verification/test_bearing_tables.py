"""Bearing coefficients that change with the spin speed (docs/model.md sect. 12, docs/verification.md sect. 16)."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
from scipy.optimize import brentq

from rotors import flexible_rotor, tiny_rotor
from rotorsweep.analysis import harmonic, modal, reduction
from rotorsweep.analysis.dynamics import reduce
from rotorsweep.analysis.reduction import modal_basis
from rotorsweep.analysis.response import steady_whirl
from rotorsweep.analysis.transient import RunupProblem, integrate
from rotorsweep.rotor.case import case_from_dict
from rotorsweep.rotor.drive import ConstantTorque, PrescribedSpeed, SpinLoad
from rotorsweep.rotor.model import build_model
from rotorsweep.simulation.runup import run_case

SPEEDS = [0.0, 100.0, 250.0, 400.0]  # rad/s


TABLE = {  # a fluid-film-like law: direct stiffness and damping fall, cross-coupling grows
    "speeds": SPEEDS,
    "kxx": [2.0e5, 1.6e5, 1.2e5, 1.0e5],
    "kyy": [3.0e5, 2.4e5, 1.6e5, 1.3e5],
    "kxy": [0.0, 4e3, 1e4, 1.5e4],
    "kyx": [0.0, -4e3, -1e4, -1.5e4],
    "cxx": [300.0, 250.0, 200.0, 150.0],
    "cyy": 250.0,
    "cxy": [0.0, 5.0, 10.0, 20.0],
}


def tabled(case: dict, table: dict = TABLE) -> dict:
    """``case`` with every bearing's coefficients replaced by ``table``."""
    case["bearing"] = [{k: b[k] for k in ("node", "z") if k in b} | table for b in case["bearing"]]
    return case


def constant_table(case: dict) -> dict:
    """``case`` with every bearing coefficient given as a table of equal values."""
    keys = ("kxx", "kyy", "kxy", "kyx", "cxx", "cyy")
    case["bearing"] = [b | {"speeds": SPEEDS} | {k: [b.get(k, 0.0)] * len(SPEEDS) for k in keys}
                       for b in case["bearing"]]
    return case


# --- modes, response: the coefficients at each speed -----------------------------------------


def test_constant_table_equals_constant_bearings():
    """A table of equal values is the constant bearing exactly: modes, response, run-up kernel."""
    plain, table = (build_model(case_from_dict(c)) for c in (flexible_rotor(kxy=2e4), constant_table(flexible_rotor(kxy=2e4))))
    assert table.bearings.tabulated and not plain.bearings.tabulated
    a, b = (modal.critical_speeds(m, 1500.0) for m in (plain, table))
    np.testing.assert_allclose(a.speed, b.speed, rtol=1e-12)
    speeds = np.linspace(20.0, 1500.0, 37)
    np.testing.assert_allclose(harmonic.unit_response(table, speeds), harmonic.unit_response(plain, speeds), rtol=1e-12)
    np.testing.assert_allclose(steady_whirl(table, speeds).resistive_torque,
                               steady_whirl(plain, speeds).resistive_torque, rtol=1e-10)
    basis = modal_basis(plain, 3000.0)
    y = np.random.default_rng(3).normal(size=2 * basis.shape[1] + 5) * 1e-4
    y[basis.shape[1] + 1 + basis.shape[1]] = 180.0  # psi_d inside the table
    outs = [RunupProblem(reduce(m, basis), ConstantTorque(0.2, 180.0)).rhs(1, False)(0.0, y) for m in (plain, table)]
    np.testing.assert_allclose(outs[1], outs[0], rtol=1e-12, atol=1e-12 * np.abs(outs[0]).max())


def test_response_at_a_speed_is_the_constant_response_there():
    model = build_model(case_from_dict(tabled(flexible_rotor(elements=6))))
    speeds = np.array([30.0, 100.0, 170.0, 320.0, 600.0])  # on, between and beyond the table speeds
    fast = harmonic.response_function(model)(speeds)
    basis = modal_basis(model, 4000.0)
    reduced = harmonic.response_function(model, basis)(speeds)
    for k, speed in enumerate(speeds):
        frozen = model.at_speed(speed)
        assert not frozen.bearings.tabulated
        exact = harmonic.steady_response(frozen, [speed])[0]
        np.testing.assert_allclose(harmonic.steady_response(model, [speed])[0], exact, rtol=1e-12, atol=1e-18)
        np.testing.assert_allclose(fast[k], exact, rtol=1e-10, atol=1e-12 * np.abs(exact).max())
        np.testing.assert_allclose(reduced[k], harmonic.steady_response(frozen, [speed], basis)[0],
                                   rtol=1e-10, atol=1e-12 * np.abs(exact).max())
        whirl, whirl_frozen = steady_whirl(model, [speed]), steady_whirl(frozen, [speed])
        np.testing.assert_allclose(whirl.bearing_force, whirl_frozen.bearing_force, rtol=1e-9)
        np.testing.assert_allclose(whirl.resistive_torque, whirl_frozen.resistive_torque, rtol=1e-9)


def test_banded_response_follows_the_table(monkeypatch):
    """Band storage against dense solves of ``Z(W) X = F``: both backward stable, so they differ by rounding
    of about ``eps cond(Z)`` relative (cond(Z) ~ 4e6 here, so 1e-9); allowed 20 x that, normwise."""
    model = build_model(case_from_dict(tabled(flexible_rotor(elements=24))))
    speeds = np.array([60.0, 180.0, 330.0, 500.0])
    banded = harmonic.response_function(model)(speeds)
    monkeypatch.setattr(harmonic, "BANDED_RATIO", 10**6)  # dense solves
    dense = harmonic.response_function(model)(speeds)
    for speed, x_banded, x_dense in zip(speeds, banded, dense, strict=True):
        frozen = model.at_speed(speed)
        z = frozen.stiffness + 1j * speed * frozen.damping + speed**2 * (1j * frozen.gyroscopic - frozen.linear_mass())
        rounding = np.finfo(float).eps * np.linalg.cond(z)
        assert np.linalg.norm(x_banded - x_dense) <= 20 * rounding * np.linalg.norm(x_dense)


def test_jeffcott_critical_is_the_crossing_of_the_stiffness_law(jeffcott):
    """``Omega = omega_d(k_b(Omega))``: the modes' 1X critical against the one-DOF closed form."""
    rotor = jeffcott(zeta=0.01)
    kb, speeds = rotor.bearing_stiffness, [0.0, 25.0, 40.0, 60.0]
    law = [kb, 1.3 * kb, 2.0 * kb, 2.5 * kb]  # stiffening: the critical moves well above sqrt(2 k_b(0) / m)
    case = rotor.case({"kind": "speed", "initial_speed": 0.0})
    for b in case["bearing"]:
        b |= {"speeds": speeds, "kxx": law, "kyy": law}
    model = build_model(case_from_dict(case))
    found = modal.critical_speeds(model, 80.0).forward

    def excess(w):
        k = 2.0 * np.interp(w, speeds, law)
        zeta = rotor.damping / (2.0 * np.sqrt(k * rotor.mass))
        return np.sqrt(k / rotor.mass) * np.sqrt(1.0 - zeta**2) - w

    closed = brentq(excess, 1.0, 80.0, xtol=1e-12)
    assert closed > 1.3 * rotor.omega_d
    np.testing.assert_allclose(found[0], closed, rtol=1e-5)  # the shaft is not quite rigid: 8e-7
    frozen = modal.critical_speeds(model.at_speed(found[0]), 80.0).forward  # the same root, frozen there
    # the forward and backward modes are a nearly degenerate pair of a non-symmetric eigenproblem: rounding
    # moves them by ~sqrt(eps) = 1.5e-8 relative (1.8e-8 measured); allowed 100 x that
    np.testing.assert_allclose(frozen[0], found[0], rtol=100 * np.sqrt(np.finfo(float).eps))
    campbell = modal.campbell(model, [0.0, found[0]], 2)  # the Campbell diagram at that speed crosses 1X
    assert np.min(np.abs(campbell.frequency[1] - found[0])) < 1e-6 * found[0]


# --- the run: numpy twin, energy ledger, basis ------------------------------------------------


def table_rotor(order=4, **run):
    """``flexible_rotor`` on the ``TABLE`` bearings, run up from 60 to 460 rad/s in 0.4 s: through all table speeds."""
    return tabled(flexible_rotor(order=order, drive={"kind": "torque", "acceleration": 1000.0, "initial_speed": 60.0},
                                 run={"duration": 0.4, "output_rate": 1000.0, **run}))


@pytest.mark.parametrize("order, model_keys", [
    (2, {}), (4, {}), (4, {"gravity": [0.0, -9.81], "axial": "immovable"}), (4, {"axial": "free"}),
], ids=["order-2", "order-4", "order-4-gravity-immovable", "order-4-free"])
def test_compiled_kernel_equals_the_numpy_twin_with_tables(order, model_keys):
    """The tabulated kernel against the numpy twin, alone and with the other supports (gravity, axial)."""
    case = table_rotor(order)
    case["model"] |= model_keys
    model = build_model(case_from_dict(case))
    dyn = reduce(model, modal_basis(model, 3000.0))
    rng = np.random.default_rng(order)
    r = dyn.size
    for drive in (ConstantTorque(0.3, 200.0), PrescribedSpeed(200.0, 40.0)):
        compiled, twin = RunupProblem(dyn, drive, SpinLoad(0.01)), RunupProblem(dyn, drive, SpinLoad(0.01), compiled=False)
        for speed in (-5.0, 0.0, 50.0, 100.0, 170.0, 399.0, 900.0):  # below, on, inside and beyond the table
            y = np.concatenate([rng.normal(size=r) * 1e-4, [1.0], rng.normal(size=r) * 1e-2, [speed], np.zeros(3)])
            a, b = compiled.rhs(1, False)(0.1, y), twin.rhs(1, False)(0.1, y)
            np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())


def test_lagrange_equations_with_the_bearing_law():
    """The lateral forces are ``-dU/deta - C(psi_d) eta_d`` with ``U = 1/2 eta' K(psi_d) eta`` (frozen speed)."""
    model = build_model(case_from_dict(table_rotor(order=2)))
    dyn = reduce(model, modal_basis(model, 3000.0))
    r, rng = dyn.size, np.random.default_rng(7)
    q, qd = np.append(rng.normal(size=r) * 1e-4, 0.3), np.append(np.zeros(r), 170.0)
    _, f = dyn.mass_and_forces(q, qd)
    frozen = reduce(model.at_speed(170.0), dyn.basis)
    _, f_frozen = frozen.mass_and_forces(q, qd)
    np.testing.assert_allclose(f, f_frozen, rtol=1e-10, atol=1e-12 * np.abs(f).max())
    step = 1e-7
    potential = lambda eta: dyn.energies(np.append(eta, 0.3)[:, None], qd[:, None])[1][0]  # noqa: E731
    gradient = [(potential(q[:r] + step * e) - potential(q[:r] - step * e)) / (2 * step) for e in np.eye(r)]
    np.testing.assert_allclose(gradient, dyn.at_speed("stiffness", 170.0) @ q[:r], rtol=1e-6)


def test_energy_ledger_closes_through_the_table():
    """``T + U(psi_d) + W_diss + W_load - W_drive`` stays constant while the bearings change with speed;
    the work of the changing stiffness, ``-1/2 eta' (dK_s/dpsi_d) eta psi_dd`` in ``W_diss``, is what closes it."""
    model = build_model(case_from_dict(table_rotor(order=4)))
    dyn = reduce(model, modal_basis(model, 3000.0))
    problem = RunupProblem(dyn, ConstantTorque(1000.0 * dyn.spin_inertia, 60.0))
    y0 = problem.initial_state()
    y0[0] = 1e-4  # a free vibration on top of the unbalance response, so eta' dK eta is not small
    chunks = list(integrate(problem, 0.4, 2000.0, 0.4, 1e-10, 1e-13, "DOP853", y0))
    t, y = np.concatenate([c.t for c in chunks]), np.hstack([c.y for c in chunks])
    q, qd, work = problem.split(y)
    assert qd[-1].min() < SPEEDS[1] and SPEEDS[2] < qd[-1].max()  # two table speeds are crossed
    kinetic, potential = dyn.energies(q, qd)
    balance = kinetic + potential + work[2] + work[1] - work[0]
    drift = np.abs(balance - balance[0]).max()
    psidd = np.gradient(qd[-1], t)
    r = dyn.size
    parametric = np.array([0.5 * q[:r, k] @ dyn.stiffness_rate(qd[-1, k]) @ q[:r, k] * psidd[k] for k in range(t.size)])
    parametric_work = np.abs(np.cumsum(0.5 * (parametric[1:] + parametric[:-1]) * np.diff(t))).max()
    assert drift < 1e-7 * work[0, -1]
    assert parametric_work > 1e3 * drift  # without that term the ledger would be off by this much


@pytest.mark.slow
def test_modal_run_converges_to_the_full_run(tmp_path, monkeypatch):
    """Modes at rest + those of the other bearing states: bearing loads and every node's response against the full FE run;
    the same number of modes at rest without the other bearing states' modes is about 80 times worse."""
    tight = {"rtol": 1e-9, "atol": 1e-12}

    def run(method, name):
        return h5py.File(run_case(case_from_dict(table_rotor(order=2, method=method, **tight)), tmp_path / name).path)

    full, modal_run = run("full", "full.h5"), run("modal", "modal.h5")
    keys = ("response/u", "response/v", "bearing/force_x", "bearing/force_y")
    error = {k: np.abs(modal_run[k][()] - full[k][()]).max() / np.abs(full[k][()]).max() for k in keys}
    assert max(error[k] for k in keys[:2]) < 5e-4 and max(error[k] for k in keys[2:]) < 2e-3
    monkeypatch.setattr(reduction, "with_bearing_states", lambda model, basis, tolerance=0.0: basis)
    bare = run("modal", "bare.h5")
    assert bare.attrs["modes_kept"] == modal_run.attrs["modes_kept"]
    worse = np.abs(bare["response/v"][()] - full["response/v"][()]).max() / np.abs(full["response/v"][()]).max()
    assert worse > 20 * error["response/v"]


def test_run_with_a_constant_table_is_the_constant_run(tmp_path):
    """The whole run-up through the table path (its own kernel, sampler, ledger) equals the constant run,
    step for step, to rounding: the two kernels are compiled apart, numba's fast-math may round their
    sums differently by an ulp, and along the run such differences grow to about 1e-11 of the largest
    value (measured on a fresh compile); 1e-9 is allowed, a thousandth of the run's rtol."""
    files = []
    for name, case in (("plain", tiny_rotor()), ("table", constant_table(tiny_rotor()))):
        run_case(case_from_dict(case), tmp_path / f"{name}.h5")
        files.append(h5py.File(tmp_path / f"{name}.h5"))
    plain, table = files
    assert plain.attrs["nfev"] == table.attrs["nfev"] and plain.attrs["modes_kept"] == table.attrs["modes_kept"]
    for key in ("spin/speed", "response/u", "response/v", "energy/kinetic", "energy/dissipated",
                "energy/potential", "bearing/force_x", "bearing/force_y"):
        np.testing.assert_allclose(table[key][()], plain[key][()], rtol=1e-9, atol=1e-9 * np.abs(plain[key][()]).max())
