"""Gravity (``model.gravity``): the weight, the static equilibrium and the linearisation about it,
and the key's checks."""

from __future__ import annotations

import dataclasses
import math

import h5py
import numpy as np
import pytest

from checks import RNG_SEED, isolate, lagrange_by_finite_differences, random_rotor_state
from rotors import flexible_rotor, small_rotor
from rotorsweep.analysis.dynamics import reduce
from rotorsweep.analysis.modal import modal_analysis
from rotorsweep.analysis.reduction import modal_basis
from rotorsweep.analysis.statics import about_equilibrium, static_sag, stretching_tangent
from rotorsweep.analysis.transient import HELD, RunupProblem, integrate
from rotorsweep.errors import CaseError
from rotorsweep.rotor.case import case_from_dict
from rotorsweep.rotor.drive import ConstantTorque, PrescribedSpeed, SpinLoad
from rotorsweep.rotor.fem import DOFS_PER_NODE, PHI, U, V, dof
from rotorsweep.rotor.model import build_model
from rotorsweep.simulation.plan import choose_formulation
from rotorsweep.simulation.runup import run_case

G = 9.81


RHO, E, LENGTH, RADIUS, K_BEARING = 2700.0, 70e9, 1.2, 0.025, 1e5


AREA, INERTIA = math.pi * RADIUS**2, math.pi * RADIUS**4 / 4.0


def beam_on_springs(elements: int, order: int = 2, disk_mass: float | None = None, gravity=(0.0, -G)) -> dict:
    """The paper's shaft (no unbalance) on two end springs ``K_BEARING``, optionally a central disk."""
    case = flexible_rotor(elements=elements, disk=False, order=order)
    case.pop("unbalance")
    case["model"]["gravity"] = list(gravity)
    if disk_mass is not None:
        case["disk"] = [{"z": LENGTH / 2, "mass": disk_mass, "polar_inertia": 0.02, "diametral_inertia": 0.01}]
    return case


def closed_form_sag(z: np.ndarray, disk_mass: float = 0.0) -> np.ndarray:
    """Downward deflection (m) of a uniform beam on two end springs under its weight and a central load.

    Rigid part ``W_total / (2 k)`` plus the simply supported beam: ``w z (L^3 - 2 L z^2 + z^3) / (24 EI)``
    for the line load ``w = rho A g`` and ``P z (3 L^2 - 4 z^2) / (48 EI)`` (z <= L/2, mirrored) for ``P``;
    at mid-span ``W/(2k) + 5 w L^4 / (384 EI)`` and ``P/(2k) + P L^3 / (48 EI)``.
    """
    w, p, ei = RHO * AREA * G, disk_mass * G, E * INERTIA
    near = np.minimum(z, LENGTH - z)
    return ((w * LENGTH + p) / (2 * K_BEARING) + w * z * (LENGTH**3 - 2 * LENGTH * z**2 + z**3) / (24 * ei)
            + p * near * (3 * LENGTH**2 - 4 * near**2) / (48 * ei))


def test_gravity_key_states_its_unit_and_rejects_a_wrong_shape():
    case = beam_on_springs(2)
    case["model"]["gravity"] = [0.0]
    with pytest.raises(CaseError, match=r"model\.gravity.*an array of 2 finite numbers \(m/s\^2\)"):
        case_from_dict(case)
    case["model"]["gravity"] = 9.81
    with pytest.raises(CaseError, match=r"model\.gravity.*m/s\^2"):
        case_from_dict(case)


def test_consistent_weight_is_the_mass_matrix_on_a_rigid_translation():
    """``W = M0 g_field`` (exact for Hermite elements) and the element loads ``w L/2``, ``-+ w L^2/12``."""
    case = beam_on_springs(3, disk_mass=2.0, gravity=(3.0, -G))
    model = build_model(case_from_dict(case))
    rigid = np.zeros(model.n_dofs)
    rigid[U::DOFS_PER_NODE], rigid[V::DOFS_PER_NODE] = 3.0, -G
    np.testing.assert_allclose(model.weight(), model.mass @ rigid, rtol=0, atol=1e-12 * np.abs(model.weight()).max())

    plain = build_model(case_from_dict(beam_on_springs(3)))
    w, le = RHO * AREA * G, LENGTH / 3
    expected = np.zeros(plain.n_dofs)
    for left in range(3):  # element by element: forces -w le/2 at both ends, moments of the vertical load on phi
        expected[[dof(left, V), dof(left + 1, V)]] -= w * le / 2
        expected[dof(left, PHI)] += w * le**2 / 12  # phi = -dv/dz: the moment's sign flips against theta's
        expected[dof(left + 1, PHI)] -= w * le**2 / 12
    np.testing.assert_allclose(plain.weight(), expected, rtol=0, atol=1e-12 * w * LENGTH)


@pytest.mark.parametrize("elements", [2, 4, 8])
@pytest.mark.parametrize("disk_mass", [0.0, 2.0], ids=["beam", "disk"])
def test_sag_of_a_beam_on_two_end_springs_is_the_closed_form(elements, disk_mass):
    """Order 2: the nodal sag is the closed form on every mesh (Hermite elements are nodally exact for
    these loads), at every node; order 4 stiffens it slightly (the stretching of the sagged shaft)."""
    case = beam_on_springs(elements, disk_mass=disk_mass if disk_mass else None)
    model = build_model(case_from_dict(case))
    sag = static_sag(model)
    truth = -closed_form_sag(model.mesh.z, disk_mass)
    error = np.abs(sag[V::DOFS_PER_NODE] - truth).max() / np.abs(truth).max()
    print(f"measured: sag {elements} elements, disk {disk_mass} kg: mid-span {sag[dof(elements // 2, V)]:.6e} m, "
          f"relative error {error:.1e}")
    assert error < 1e-10
    assert np.abs(sag[U::DOFS_PER_NODE]).max() == 0.0
    quartic = static_sag(build_model(case_from_dict(beam_on_springs(elements, 4, disk_mass or None))))
    hardening = 1.0 - quartic[dof(elements // 2, V)] / sag[dof(elements // 2, V)]
    print(f"measured: order-4 hardening of the mid-span sag {hardening:.2e}")
    assert 0.0 < hardening < 1e-4


@pytest.mark.parametrize("order", [2, 4])
@pytest.mark.parametrize("basis", ["full", "modal"])
def test_weight_forces_are_lagranges_equations_of_the_potential(order, basis):
    """``mass_and_forces`` against eq 31 by finite differences of ``energies`` with gravity (oblique, 3 g).

    At rest (``q_d = 0``) with only the unbalance masses kept, the force is the weight alone (shaft,
    disk and the exact unbalance weight with its spin torque); then everything together at random states.
    """
    case, _ = small_rotor(order, kxy=2e4, damping=30.0)
    case["model"]["gravity"] = [10.0, -3 * G]
    model = build_model(case_from_dict(case))
    dyn = reduce(model, modal_basis(model, None if basis == "full" else 3000.0))
    rng = np.random.default_rng(RNG_SEED + 11 * order)
    weight_only = isolate(dyn, ("unbalance",))
    for _ in range(3):
        q, _ = random_rotor_state(dyn, rng)
        rest = np.zeros_like(q)
        _, f = weight_only.mass_and_forces(q, rest)
        _, f_fd = lagrange_by_finite_differences(weight_only, q, rest)
        assert abs(f[-1]) > 1e-6  # the unbalance weight turns the spin
        np.testing.assert_allclose(f, f_fd, rtol=0, atol=1e-8 * np.abs(f_fd).max())
        q, qd = random_rotor_state(dyn, rng)
        m, f = dyn.mass_and_forces(q, qd)
        m_fd, f_fd = lagrange_by_finite_differences(dyn, q, qd)
        np.testing.assert_allclose(f, f_fd, rtol=0, atol=1e-8 * np.abs(f_fd).max())
        np.testing.assert_allclose(m, m_fd, rtol=0, atol=1e-10 * np.abs(m).max())
    mutated = dataclasses.replace(weight_only, weight=1.01 * weight_only.weight)
    _, f_fd = lagrange_by_finite_differences(weight_only, q, rest)
    bad = np.abs(mutated.mass_and_forces(q, rest)[1] - f_fd).max()
    assert bad > 1e-3 * np.abs(f_fd).max()  # the check sees a 1 % error in the weight


@pytest.mark.parametrize("order", [2, 4])
def test_compiled_kernel_with_gravity_equals_the_numpy_reference(order):
    case, _ = small_rotor(order, kxy=2e4, damping=30.0)
    case["model"]["gravity"] = [2.0, -G]
    model = build_model(case_from_dict(case))
    dyn = reduce(model, modal_basis(model, 3000.0))
    rng = np.random.default_rng(RNG_SEED + order)
    for drive in (ConstantTorque(0.3, 200.0), PrescribedSpeed(200.0, 40.0)):
        problem, twin = RunupProblem(dyn, drive, SpinLoad(0.05)), RunupProblem(dyn, drive, SpinLoad(0.05), compiled=False)
        for motion in (1, HELD):
            for _ in range(3):
                q, qd = random_rotor_state(dyn, rng)
                y = np.concatenate([q, qd, rng.normal(size=3)])
                compiled, reference = problem.rhs(motion, False)(0.3, y), twin.rhs(motion, False)(0.3, y)
                np.testing.assert_allclose(compiled, reference, rtol=1e-9, atol=1e-9 * np.max(np.abs(reference)))


@pytest.mark.parametrize("axial", ["local", "immovable", "free"])
def test_stretching_tangent_is_the_derivative_of_the_force(axial):
    """``stretching_tangent`` against central differences of the order-4 force at the sag (and beyond),
    for each ``model.axial`` (free: no stretching, a zero tangent)."""
    case, _ = small_rotor(4)
    case["model"]["axial"] = axial
    model = build_model(case_from_dict(case))
    dyn = isolate(reduce(model, np.eye(model.n_dofs)), ("axial",))
    eta, _ = random_rotor_state(dyn, np.random.default_rng(RNG_SEED))
    eta = eta[:-1]
    h, r = 1e-7, dyn.size
    rest = np.zeros(r + 1)
    columns = [(dyn.mass_and_forces(np.append(eta - h * e, 0.0), rest)[1][:r]
                - dyn.mass_and_forces(np.append(eta + h * e, 0.0), rest)[1][:r]) / (2 * h) for e in np.eye(r)]
    tangent = stretching_tangent(dyn, eta)
    scale = np.abs(np.array(columns)).max()
    if axial == "free":
        assert not tangent.any() and scale == 0.0
        return
    np.testing.assert_allclose(tangent, np.array(columns).T, rtol=0, atol=1e-6 * scale)


def test_a_rotor_at_rest_under_gravity_stays_put(tmp_path):
    """Zero unbalance, zero spin: the run starts in the equilibrium and stays there (no drop transient).

    The kept modes hold the full model's sag within the completeness tolerance (``sag_error``), the
    reduced equilibrium plus the static residual is the sag, and the full formulation starts from it.
    Mutation: the same run started from the undeformed shape drops and rings with the whole sag.
    """
    case = beam_on_springs(4, order=4, disk_mass=2.0)
    case["drive"] = {"kind": "torque", "torque": 0.0}
    case["run"] = {"duration": 0.2, "output_rate": 500.0, "rtol": 1e-9, "atol": 1e-12}
    loaded = case_from_dict(case)
    model = build_model(loaded)
    sag = static_sag(model)
    full = choose_formulation(loaded.model_copy(update={"run": loaded.run.model_copy(update={"method": "full"})}),
                              model, (0.0, 0.0), sag=sag)
    np.testing.assert_allclose(full.rest, sag, rtol=0, atol=1e-12 * np.abs(sag).max())
    formulation = choose_formulation(loaded, model, (0.0, 0.0), sag=sag)
    dyn = formulation.dynamics
    translation = lambda x: np.hypot(x[U::DOFS_PER_NODE], x[V::DOFS_PER_NODE])  # noqa: E731
    missed = translation(formulation.static_residual).max() / translation(sag).max()
    assert missed < loaded.run.completeness_tolerance

    run_case(loaded, tmp_path / "rest.h5")
    with h5py.File(tmp_path / "rest.h5", "r") as f:
        motion = max(np.abs(f["response"][c][()] - f["static"][c][()]).max() for c in ("u", "v"))
    still = motion / np.abs(sag).max()

    problem = RunupProblem(dyn, ConstantTorque(0.0, 0.0))  # from the undeformed shape
    atol = problem.absolute_tolerance(1e-12, float(np.abs(dyn.basis).max()), 1000.0)
    y = np.hstack([c.y for c in integrate(problem, 0.2, 500.0, 0.2, 1e-9, atol, "DOP853")])
    dropped = np.abs(dyn.lateral(y[: dyn.size]) - dyn.lateral(formulation.rest)[:, None]).max() / np.abs(sag).max()
    print(f"measured: at rest under gravity: sag missed by the kept modes {missed:.1e}, "
          f"max |x - x_static| / sag {still:.1e}; started undeformed {dropped:.2f}")
    assert still < 1e-9
    assert dropped > 0.5


def gravity_run(tmp_path, gravity, name, order=2, duration=0.6, drive=None):
    """A torque-driven run-up of the flexible rotor (disk, unbalance): its summary, open file and model."""
    case = flexible_rotor(order=order, drive=drive or {"kind": "torque", "acceleration": 400.0, "initial_speed": 50.0},
                          run={"duration": duration, "output_rate": 1000.0, "rtol": 1e-9, "atol": 1e-11})
    if gravity is not None:
        case["model"]["gravity"] = list(gravity)
    loaded = case_from_dict(case)
    summary = run_case(loaded, tmp_path / name)
    return summary, h5py.File(tmp_path / name, "r"), build_model(loaded)


def test_the_vibration_about_the_sag_is_the_run_without_gravity_at_order_2(tmp_path):
    """Superposition (order 2): response minus the stored sag is the response without gravity, up to the
    unbalance weight's own once-per-revolution force; the verdict's peaks are the same vibration."""
    speed = {"kind": "speed", "acceleration": 400.0, "initial_speed": 50.0}
    plain, f0, _ = gravity_run(tmp_path, None, "plain.h5", drive=speed)
    heavy, f1, model = gravity_run(tmp_path, (0.0, -G), "heavy.h5", drive=speed)
    with f0, f1:
        assert "static" not in f0
        g = f1["static"]
        assert g["v"].attrs["units"] == "m" and g["phi"].attrs["units"] == "rad" and g["bearing_force_y"].attrs["units"] == "N"
        np.testing.assert_array_equal(g.attrs["gravity"], [0.0, -G])
        np.testing.assert_allclose(np.column_stack([g[c][()] for c in ("u", "v", "phi", "theta")]).ravel(),
                                   static_sag(model), rtol=0, atol=1e-12)
        carried = -model.weight()[V::DOFS_PER_NODE].sum() + model.unbalances.mass.sum() * G
        assert g["bearing_force_y"][()].sum() == pytest.approx(carried, rel=1e-9)  # the bearings carry it all
        vibration = {c: f1["response"][c][()] - g[c][()] for c in ("u", "v")}
        scale = np.abs(f0["response/v"][()]).max()
        error = max(np.abs(vibration[c] - f0["response"][c][()]).max() for c in ("u", "v")) / scale
        sag = np.abs(g["v"][()]).max()
        print(f"measured: order 2 superposition error {error:.1e} of the vibration ({scale:.2e} m; sag {sag:.2e} m)")
        assert error < 1e-3
        assert np.abs(f1["response/v"][()]).max() > sag  # the file holds the total deflection
    np.testing.assert_allclose(heavy.verdict.peak_amplitude, plain.verdict.peak_amplitude, rtol=1e-3)


def test_energy_ledger_closes_with_gravity_and_unbalance_at_order_4(tmp_path):
    """``Delta(T + U) = W_drive - W_load - W_diss`` with the gravitational potential in ``U``.

    The potential's once-per-revolution swing (the unbalance mass lifted and lowered, ``2 m_u g eps``) is
    far above the error, so the ledger would not close without it.
    """
    _, f, _ = gravity_run(tmp_path, (0.0, -G), "ledger.h5", order=4, duration=0.5)
    with f:
        e = {k: f["energy"][k][()] for k in f["energy"]}
    stored = e["kinetic"] + e["potential"] - e["kinetic"][0] - e["potential"][0]
    supplied = e["drive_work"] - e["load_work"] - e["dissipated"]
    error = np.abs(stored - supplied).max()
    swing = 2 * 3e-3 * G * 0.025
    print(f"measured: ledger under gravity: error {error:.1e} J, error/drive {error / e['drive_work'].max():.1e}, "
          f"unbalance lift 2 m_u g eps = {swing:.1e} J")
    assert error < 1e-6 * e["drive_work"].max()
    assert error < 1e-3 * swing


def test_modes_about_the_sag():
    """Order 2: gravity changes nothing; order 4: the sag's stretching stiffens, vertical more than horizontal."""
    case = flexible_rotor(order=4, disk=False, elements=6)
    plain = build_model(case_from_dict(case))
    case["model"]["gravity"] = [0.0, -G]
    heavy = build_model(case_from_dict(case))
    assert about_equilibrium(plain) is plain
    free = modal_analysis(plain, 1500.0, 3, 6)
    stiffened = modal_analysis(about_equilibrium(heavy), 1500.0, 3, 6)
    shift = stiffened.natural_frequencies - free.natural_frequencies
    print(f"measured: order-4 shift of the natural frequencies at rest by the sag: {shift} rad/s")
    assert np.all(shift >= -1e-9 * free.natural_frequencies)
    assert shift[:4].max() > 1e-7 * free.natural_frequencies[0]
    case["model"]["order"] = 2
    linear = build_model(case_from_dict(case))
    assert about_equilibrium(linear).stiffness is linear.stiffness


def test_response_is_linearised_about_the_sag():
    """``rotorsweep response``: at order 2 gravity changes nothing; at order 4 the criticals rise with the
    tangent stiffness and the nonlinear whirl is declined with a note."""
    from rotorsweep.simulation.response_io import compute_response

    case = flexible_rotor(order=2, disk=False, drive={"kind": "torque", "torque": 0.1})
    case["response"] = {"max_speed": 400.0, "points": 40, "nonlinear": True}
    plain = compute_response(case_from_dict(case))
    case["model"]["gravity"] = [0.0, -G]
    heavy = compute_response(case_from_dict(case))
    np.testing.assert_array_equal(heavy.whirl.speed, plain.whirl.speed)
    np.testing.assert_array_equal(heavy.whirl.x, plain.whirl.x)
    case["model"]["order"] = 4
    quartic = compute_response(case_from_dict(case))
    assert "model.gravity" in quartic.nonlinear.note
    shift = np.array([q.speed - p.speed for q, p in zip(quartic.resonances, plain.resonances, strict=True)])
    print(f"measured: response criticals about the sag (order 4): shift {shift} rad/s")
    assert np.all(shift > 0)


def test_the_kernel_without_gravity_takes_the_operators_but_the_gravity_ones():
    """``equations_without_gravity`` (what a run without gravity calls) takes ``KernelOperators`` less
    ``weight`` and ``gravity``, and gives what ``equations_of_motion`` gives with them empty (to an ulp:
    the two entries are compiled apart, under fast-math)."""
    import inspect

    from rotorsweep.analysis.kernels import KernelOperators, equations_of_motion, equations_without_gravity

    parameters = list(inspect.signature(equations_without_gravity.py_func).parameters)
    assert tuple(parameters[4:]) == KernelOperators._fields[:-2] and KernelOperators._fields[-2:] == ("weight", "gravity")
    _, model = small_rotor(4, kxy=2e4, damping=30.0)
    dyn = reduce(model, modal_basis(model, 3000.0))
    operators = dyn.kernel_operators()
    assert operators.weight.size == 0 and operators.gravity.size == 0
    q, qd = random_rotor_state(dyn, np.random.default_rng(RNG_SEED))
    y = np.concatenate([q, qd, np.zeros(3)])
    expected = equations_of_motion(y, 0.3, math.nan, 0.05, *operators)
    np.testing.assert_allclose(equations_without_gravity(y, 0.3, math.nan, 0.05, *operators[:-2]), expected,
                               rtol=1e-14, atol=1e-14 * np.abs(expected).max())
