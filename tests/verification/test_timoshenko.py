"""The Timoshenko shaft element against the exact pinned-pinned Timoshenko beam (docs/model.md, sect. 13).

Truth: a uniform beam pinned at both ends has the exact modes ``u = U sin(k z)``, ``beta = B cos(k z)``,
``k = n pi / L``.  The equations ``rho A u_tt = kappa G A (u'' - beta')`` and
``rho I beta_tt = EI beta'' + kappa G A (u' - beta)`` (with ``rho I (w^2 - 2 Omega w)`` for the forward
whirl of the spinning shaft, polar inertia ``2 rho I``) then give the frequency equation

    (kappa G A k^2 - rho A w^2) (EI k^2 + kappa G A - rho I (w^2 - 2 s Omega w)) - (kappa G A k)^2 = 0,

``s = +1`` forward, ``-1`` backward, whose lowest root is the bending frequency.  The pinned ends are
exact constraints here (``u = v = 0`` eliminated), so the finite-element frequencies are Rayleigh-Ritz
upper bounds that converge to it.
"""

import json

import numpy as np
import pytest
import scipy.linalg

from rotors import ROOT, runner
from rotorsweep.analysis import modal
from rotorsweep.analysis.statics import static_sag
from rotorsweep.rotor import model as model_module
from rotorsweep.rotor.case import case_from_dict, load_case
from rotorsweep.rotor.fem import U, V, dof
from rotorsweep.rotor.model import build_model, section_properties, shear_coefficient
from rotorsweep.ui import cli

E, RHO, NU = 2.0e11, 7800.0, 0.3
G = E / (2.0 * (1.0 + NU))
RADIUS = 0.05  # m


def shaft_case(slenderness: float, elements: int, *, beam="timoshenko", inner=0.0, k=0.0) -> dict:
    """A steel shaft of length ``slenderness`` x diameter on two bearings of stiffness ``k`` (N/m) at its ends."""
    length = slenderness * 2.0 * RADIUS
    return {
        "material": {"density": RHO, "youngs_modulus": E, "poisson_ratio": NU},
        "shaft": {"section": [{"length": length, "radius": RADIUS, "inner_radius": inner, "elements": elements}],
                  "beam": beam},
        "bearing": [{"z": z, "kxx": k, "kyy": k} for z in (0.0, length)],
        "model": {"order": 2},
    }


def pinned_frequencies(model) -> np.ndarray:
    """Frequencies (rad/s) at rest with ``u = v = 0`` at both end nodes, one of each (x, y) pair."""
    last = model.mesh.n_nodes - 1
    keep = np.setdiff1d(np.arange(model.n_dofs), [dof(0, U), dof(0, V), dof(last, U), dof(last, V)])
    block = np.ix_(keep, keep)
    w2 = scipy.linalg.eigh(model.stiffness[block], model.mass[block], eigvals_only=True)
    return np.sqrt(w2)[::2]


def exact_pinned(n, length: float, inner: float = 0.0, speed: float = 0.0, sign: int = 1) -> np.ndarray:
    """Lowest root of the module docstring's frequency equation for modes ``n`` (rad/s)."""
    area, inertia = section_properties(np.asarray(RADIUS), np.asarray(inner))
    s = float(shear_coefficient(np.asarray(RADIUS), np.asarray(inner), NU)) * G * area
    roots = []
    for k in np.atleast_1d(n) * np.pi / length:
        a, b = s * k * k, E * inertia * k * k + s  # (a - rho A w^2)(b - rho I (w^2 - 2 s Omega w)) = (s k)^2
        ra, ri = RHO * area, RHO * inertia
        quartic = np.polymul([-ra, 0.0, a], [-ri, 2.0 * sign * ri * speed, b])
        quartic[-1] -= (s * k) ** 2
        real = np.real(np.roots(quartic)[np.abs(np.imag(np.roots(quartic))) < 1e-6])
        roots.append(real[real > 0].min())
    return np.array(roots)


@pytest.mark.parametrize("slenderness", [3.0, 5.0, 10.0, 20.0])
def test_pinned_frequencies_converge_to_the_exact_timoshenko_beam(slenderness):
    """Modes 1-3, at 8, 16 and 32 elements: upper bounds, the error falling ~4x per halving (h^2).

    The shear strain is constant on an element, so its error is O(h) and the frequencies' O(h^2)
    (measured ratios 4.0-5.5); docs/model.md, sect. 13 gives the table.
    """
    length = slenderness * 2.0 * RADIUS
    exact = exact_pinned(np.arange(1, 4), length)
    errors = np.array([pinned_frequencies(build_model(case_from_dict(shaft_case(slenderness, n))))[:3] / exact - 1.0
                       for n in (8, 16, 32)])
    assert np.all(errors > 0)
    assert np.all(errors[:-1] / errors[1:] > 3.0)
    assert np.all(errors[-1, :2] < 1e-3)


def test_hollow_shaft_uses_the_hollow_shear_coefficient():
    """A tube (bore 0.6 R, L/D = 4): the first two frequencies within 1e-3 of the exact ones with its own kappa."""
    inner = 0.6 * RADIUS
    model = build_model(case_from_dict(shaft_case(4.0, 32, inner=inner)))
    exact = exact_pinned(np.arange(1, 3), 4.0 * 2.0 * RADIUS, inner=inner)
    np.testing.assert_allclose(pinned_frequencies(model)[:2], exact, rtol=1e-3)


def test_shear_lowers_the_frequencies_of_a_stubby_shaft():
    """At L/D = 5 the Euler-Bernoulli shaft is 3 % (mode 1) to 20 % (mode 3) above the exact Timoshenko beam."""
    exact = exact_pinned(np.arange(1, 4), 5.0 * 2.0 * RADIUS)
    euler = pinned_frequencies(build_model(case_from_dict(shaft_case(5.0, 32, beam="euler-bernoulli"))))[:3]
    assert np.all(euler / exact - 1.0 > 0.02)


@pytest.mark.parametrize("factor", [1e3, 1e6])
def test_euler_bernoulli_limit_as_the_shear_rigidity_grows(monkeypatch, factor):
    """kappa G A x ``factor``: the Timoshenko shaft's frequencies approach the Euler-Bernoulli shaft's from below
    as 1/factor (measured gaps 3.3e-2 to 2.3e-1 over ``factor`` for modes 1-4)."""
    original = model_module._shear_rigidity
    monkeypatch.setattr(model_module, "_shear_rigidity", lambda case, mesh: factor * original(case, mesh))
    stiff = pinned_frequencies(build_model(case_from_dict(shaft_case(5.0, 16))))[:4]
    euler = pinned_frequencies(build_model(case_from_dict(shaft_case(5.0, 16, beam="euler-bernoulli"))))[:4]
    gap = stiff / euler - 1.0
    assert np.all(gap < 0) and np.all(-gap < 0.5 / factor)


def test_spinning_timoshenko_shaft_splits_like_the_exact_beam():
    """Forward and backward first whirl at 0 to 3000 rad/s, stiff bearings (L/D = 5), within 5e-4 of exact
    (measured 3.1e-5 to 3.2e-5: 24 elements and the bearings' 1e13 N/m compliance)."""
    length = 5.0 * 2.0 * RADIUS
    speeds = np.linspace(0.0, 3000.0, 4)
    c = modal.campbell(build_model(case_from_dict(shaft_case(5.0, 24, k=1e13))), speeds, 2)
    forward = np.array([c.frequency[i, c.whirl[i] > 0][0] for i in range(speeds.size)])
    backward = np.array([c.frequency[i, c.whirl[i] < 0][0] for i in range(speeds.size)])
    exact = lambda sign: np.array([exact_pinned(1, length, speed=s, sign=sign)[0] for s in speeds])  # noqa: E731
    np.testing.assert_allclose(forward[1:], exact(1)[1:], rtol=5e-4)
    np.testing.assert_allclose(backward[1:], exact(-1)[1:], rtol=5e-4)
    assert np.all(np.diff(forward) > 0) and np.all(np.diff(backward) < 0)


def test_sag_under_gravity_is_the_exact_timoshenko_beam_at_the_nodes():
    """L/D = 4 on two end springs k: ``W/(2k) + w z (L^3 - 2 L z^2 + z^3) / (24 EI) + w z (L - z) / (2 kappa G A)``.

    The element solves the homogeneous static equations exactly, so with the consistent weight the nodal
    sag is exact on any mesh (measured 8e-16 relative; the shear part is 6 % of the mid-span sag).
    """
    k, gravity = 1e9, 9.81
    case = shaft_case(4.0, 4, k=k)
    case["model"]["gravity"] = [0.0, -gravity]
    model = build_model(case_from_dict(case))
    length, z = 4.0 * 2.0 * RADIUS, model.mesh.z
    area, inertia = section_properties(np.asarray(RADIUS), np.asarray(0.0))
    kappa = float(shear_coefficient(np.asarray(RADIUS), np.asarray(0.0), NU))
    w = RHO * area * gravity
    truth = -(w * length / (2 * k) + w * z * (length**3 - 2 * length * z**2 + z**3) / (24 * E * inertia)
              + w * z * (length - z) / (2 * kappa * G * area))
    sag = static_sag(model)
    np.testing.assert_allclose(sag[dof(np.arange(z.size), V)], truth, rtol=1e-9)
    shear_share = (w * length**2 / (8 * kappa * G * area)) / -truth[2]
    assert shear_share > 0.02  # the shear deflection is a visible part of the sag at this L/D


def test_energy_ledger_closes_for_a_timoshenko_run(simulate, flexible):
    """A torque-driven run of the paper's shaft as a Timoshenko beam (order 2, dampers, cross-coupling):
    drive work - dissipated = Delta(T + U) within 1e-6 of the drive work."""
    case = flexible(order=2, damping=20.0, kxy=2e3, drive={"kind": "torque", "torque": 0.1, "initial_speed": 150.0},
                    run={"duration": 0.5, "rtol": 1e-10, "atol": 1e-12})
    case["shaft"]["beam"] = "timoshenko"
    case["material"]["poisson_ratio"] = 0.33
    e = simulate(case).energy
    stored = e["kinetic"] + e["potential"] - e["kinetic"][0] - e["potential"][0]
    error = np.max(np.abs(stored - (e["drive_work"] - e["load_work"] - e["dissipated"])))
    assert error < 1e-6 * np.max(np.abs(e["drive_work"]))


def test_stubby_rotor_case_is_below_its_euler_bernoulli_twin():
    """cases/stubby_rotor.toml: the first forward critical speed 1 % to 5 % below the same rotor's Euler-Bernoulli one."""
    case = load_case(ROOT / "cases" / "stubby_rotor.toml")
    twin = case.model_copy(update={"shaft": case.shaft.model_copy(update={"beam": "euler-bernoulli"})})
    criticals = [modal.critical_speeds(build_model(c), case.modes.max_speed) for c in (case, twin)]
    first = [c.speed[c.whirl > 0][0] for c in criticals]
    assert 0.01 < 1.0 - first[0] / first[1] < 0.05


def test_bearing_tables_and_the_timoshenko_shaft_together():
    """cases/fluid_film_bearings.toml as a Timoshenko shaft (L/D = 24): the same tabulated bearings; the frequencies
    at rest lower than the Euler-Bernoulli shaft's, the critical speeds within 1 % of them (measured -0.17 % to
    +0.02 %: through the speed-dependent, damped bearings a softer shaft need not lower every crossing)."""
    case = load_case(ROOT / "cases" / "fluid_film_bearings.toml", ["shaft.beam=timoshenko",
                                                                   "material.poisson_ratio=0.33", "model.order=2"])
    twin = case.model_copy(update={"shaft": case.shaft.model_copy(update={"beam": "euler-bernoulli"})})
    models = [build_model(c) for c in (case, twin)]
    assert models[0].bearings.tabulated
    at_rest = [modal.natural_frequencies(m)[:8] for m in models]
    assert np.all(at_rest[0] < at_rest[1])
    speeds = [modal.critical_speeds(m, 1500.0).speed for m in models]
    assert speeds[0].size == speeds[1].size > 0
    np.testing.assert_allclose(speeds[0], speeds[1], rtol=1e-2)


def test_stubby_rotor_modes_command(tmp_path):
    result = runner.invoke(cli.app, ["modes", str(ROOT / "cases" / "stubby_rotor.toml"), "-o", str(tmp_path / "m.h5"),
                                     "--json", "--set", "modes.speeds=5"])
    assert result.exit_code == 0, result.output
    forward = json.loads(result.stdout)["critical_speeds"]["forward"]
    assert 2500.0 < forward[0] < 2688.0  # below the Euler-Bernoulli twin's 2688.5 rad/s


@pytest.mark.slow
def test_stubby_rotor_run_passes_its_critical_speed(tmp_path):
    """The shipped case end to end (about 20 s): passed, the one critical at 2625 rad/s."""
    result = runner.invoke(cli.app, ["run", str(ROOT / "cases" / "stubby_rotor.toml"), "-o", str(tmp_path / "r.h5"),
                                     "--json", "-q"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["outcome"] == "passed"
    assert [round(c["speed"]) for c in summary["criticals"]] == [2625]
