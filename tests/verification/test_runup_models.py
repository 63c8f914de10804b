"""Run-up models verified: the steady orbit, order 4 vs 2, the modal path and its basis.

Every check is against an independent truth; docs/verification.md lists the numbers."""

from __future__ import annotations

import numpy as np
import pytest

from rotors import SOMMERFELD
from rotorsweep.analysis.modal import campbell, modes_below
from rotorsweep.analysis.reduction import modal_basis
from rotorsweep.rotor.case import case_from_dict
from rotorsweep.rotor.fem import U, V, dof
from rotorsweep.rotor.model import build_model
from rotorsweep.simulation.plan import choose_formulation

# --- 3. constant speed: the steady orbit is the harmonic unbalance response -------------------


def harmonic_response(model, speed):
    """``(K - W^2 M + i W (C + W G)) X = F`` of the linear model (M with the unbalance masses).

    An unbalance at ``x = eps cos(W t + alpha)``, ``y = eps sin(W t + alpha)`` pushes the shaft with
    ``m_u eps W^2 (cos, sin)(W t + alpha) = Re(m_u eps W^2 e^{i alpha} (1, -i) e^{i W t})``.
    """
    force = np.zeros(model.n_dofs, dtype=complex)
    u = model.unbalances
    for node, mass, eps, alpha in zip(u.node, u.mass, u.eccentricity, u.angle):
        amplitude = mass * eps * speed**2 * np.exp(1j * alpha)
        force[dof(node, U)] += amplitude
        force[dof(node, V)] += -1j * amplitude
    dynamic = model.stiffness - speed**2 * model.linear_mass() + 1j * speed * (model.damping + speed * model.gyroscopic)
    return np.linalg.solve(dynamic, force)


@pytest.mark.parametrize("speed, kyy", [(120.0, 1e5), (250.0, 1e5), (400.0, 1.5e5)],
                         ids=["below-1st-iso", "between-iso", "above-2nd-aniso"])
def test_constant_speed_orbit_is_the_harmonic_unbalance_response(simulate, flexible, fit_harmonic, speed, kyy):
    """Steady (u, v) of every node = frequency-domain solution within 0.5 % of the largest amplitude.

    Dampers of 200 N s/m give every mode zeta >= 0.05, so after 0.6 s the start transient is below
    1e-4 of the orbit; the harmonic is fitted by least squares over the last 5 revolutions.  The modal
    basis keeps modes up to 60 x the speed (truncation < 1e-4, see the modal convergence test).
    Isotropic bearings: circular orbits, y(t) = x(t - T/4), i.e. V = -i U (y lags x by 90 deg).
    """
    case = flexible(
        elements=4, damping=200.0, kyy=kyy, angle=0.5, drive={"kind": "speed", "initial_speed": speed},
        run={"duration": 0.6, "output_rate": 20 * speed / (2 * np.pi), "rtol": 1e-9, "atol": 1e-12,
             "cutoff_ratio": 60.0},
    )
    res = simulate(case)
    reference = harmonic_response(build_model(case_from_dict(case)), speed)
    period = 2 * np.pi / speed
    last = res.t >= res.t[-1] - 5 * period
    fitted_u = fit_harmonic(res.t[last], res.u[last], speed)
    fitted_v = fit_harmonic(res.t[last], res.v[last], speed)
    ref_u, ref_v = reference[0::4], reference[1::4]
    scale = max(np.abs(ref_u).max(), np.abs(ref_v).max())
    error = max(np.abs(fitted_u - ref_u).max(), np.abs(fitted_v - ref_v).max()) / scale
    print(f"measured: harmonic response W={speed} kyy={kyy:g}: max error {error:.1e} of {scale:.2e} m")
    assert error < 5e-3
    if kyy == 1e5:
        radial = res.radial[last]
        assert np.max(np.std(radial, axis=0) / np.mean(radial, axis=0)) < 1e-3  # circular
        lag = np.degrees(np.angle(fitted_v / fitted_u))
        np.testing.assert_allclose(lag, -90.0, atol=0.05)
        x_quarter_earlier = np.column_stack(
            [np.interp(res.t[last] - period / 4, res.t, res.u[:, n]) for n in range(res.u.shape[1])]
        )
        assert np.max(np.abs(res.v[last] - x_quarter_earlier)) < 2e-3 * scale
    else:
        assert np.max(np.abs(np.abs(fitted_u) - np.abs(fitted_v)) / scale) > 0.05  # elliptic: the test sees kyy


def test_overdamped_modes_are_not_critical_speeds(jeffcott):
    from rotorsweep.analysis.modal import critical_speeds

    rotor = jeffcott(**SOMMERFELD)
    case = case_from_dict(rotor.case({"kind": "torque", "torque": 0.006, "initial_speed": 20.0}, {"duration": 1.0}))
    found = critical_speeds(build_model(case), 60.0)
    assert np.all(found.damping_ratio < 0.99), (found.speed, found.damping_ratio)
    np.testing.assert_allclose(found.forward, [rotor.omega_d], rtol=1e-4)


# --- 6. order 4 minus order 2 ~ amplitude^2 -----------------------------------------------------


def steady_amplitude(simulate, flexible, order, unbalance_mass, speed, name):
    case = flexible(elements=4, damping=200.0, unbalance_mass=unbalance_mass, order=order,
                    drive={"kind": "speed", "initial_speed": speed},
                    run={"duration": 0.6, "output_rate": 20 * speed / (2 * np.pi), "rtol": 1e-10, "atol": 1e-12,
                         "cutoff_ratio": 20.0})
    res = simulate(case, name)
    last = res.t >= res.t[-1] - 5 * 2 * np.pi / speed
    return res.radial[last].mean(axis=0)


def test_order_4_correction_scales_like_amplitude_squared(simulate, flexible):
    """At 135 rad/s (0.95 x the 1st critical), A4/A2 - 1 for m_u = 40 g and 80 g: ratio (A2'/A2)^2 +- 10 %.

    Doubling m_u doubles A2 (up to the 1 % mass the unbalance adds), so the correction grows ~4 x:
    it is the 4th-order hardening of the shaft, not numerical noise (which would not scale).
    """
    speed = 135.0
    a2 = [steady_amplitude(simulate, flexible, 2, m, speed, f"o2_{m}.h5") for m in (0.04, 0.08)]
    a4 = [steady_amplitude(simulate, flexible, 4, m, speed, f"o4_{m}.h5") for m in (0.04, 0.08)]
    node = np.argmax(a2[0])
    delta = [a4[i][node] / a2[i][node] - 1 for i in range(2)]
    growth = a2[1][node] / a2[0][node]
    print(f"measured: order 4 - 2: delta {delta[0]:.3e}, {delta[1]:.3e}; ratio {delta[1] / delta[0]:.3f} "
          f"vs (A2 ratio)^2 {growth**2:.3f}")
    assert abs(delta[0]) > 1e-6
    assert 3.6 < delta[1] / delta[0] < 4.4
    assert delta[1] / delta[0] == pytest.approx(growth**2, rel=0.1)


# --- 7. modal reduction converges to the full model ---------------------------------------------


@pytest.mark.slow
def test_modal_path_converges_to_the_full_path(simulate, flexible):
    """0.3 s torque-driven from 100 rad/s (order 4, paper rotor with 4 elements): modal vs full (Radau).

    With the completeness rule off (run.completeness_tolerance = 1), the error in (u, v) falls as
    run.cutoff_ratio keeps more modes (2, 4, 6, 8 modes), and is below 0.2 % at 30; the spin speed
    agrees to 1e-4 rad/s (1e-5 at 30).  With the default completeness tolerance (1 %) even the lowest
    ratio keeps enough modes for an error below 1 %.
    """
    def case(method, ratio=3.0, completeness_tolerance=1.0):
        return flexible(elements=4, damping=20.0, disk=False, order=4,
                        drive={"kind": "torque", "torque": 0.1, "initial_speed": 100.0},
                        run={"duration": 0.3, "output_rate": 1000.0, "rtol": 1e-8, "atol": 1e-10,
                             "method": method, "cutoff_ratio": ratio,
                             "completeness_tolerance": completeness_tolerance})

    full = simulate(case("full"), "full.h5")
    assert full.attrs["method"] == "full" and full.attrs["integrator"] == "Radau"
    scale = max(np.abs(full.u).max(), np.abs(full.v).max())
    errors, kept, speed_errors = [], [], []
    for ratio in (1.5, 3.0, 12.0, 30.0):
        modal = simulate(case("modal", ratio), f"modal{ratio:g}.h5")
        errors.append(max(np.abs(modal.u - full.u).max(), np.abs(modal.v - full.v).max()) / scale)
        kept.append(int(modal.attrs["modes_kept"]))
        speed_errors.append(np.max(np.abs(modal.speed - full.speed)))
    print(f"measured: modal vs full: modes {kept}, errors {[f'{e:.1e}' for e in errors]}, "
          f"speed errors {[f'{e:.1e}' for e in speed_errors]} rad/s")
    assert max(speed_errors) < 1e-4 and speed_errors[-1] < 1e-5
    assert kept == sorted(kept) and len(set(kept)) == len(kept)
    assert all(b < a for a, b in zip(errors, errors[1:]))
    assert errors[-1] < 2e-3
    default = simulate(case("modal", 1.5, completeness_tolerance=0.01), "modal-default.h5")
    default_error = max(np.abs(default.u - full.u).max(), np.abs(default.v - full.v).max()) / scale
    print(f"measured: default completeness tolerance at ratio 1.5: {int(default.attrs['modes_kept'])} modes, "
          f"error {default_error:.1e}")
    assert default_error < 1e-2


def heavy_disk_rotor(flexible, top_speed: float, ratio: float = 1.5) -> tuple:
    """The 4-element shaft with a disk of J_p = 0.2, J_t = 0.1 kg m^2: strong gyroscopic split.

    The completeness rule is off (``run.completeness_tolerance = 1``) so that only the cutoff counts.
    """
    case = case_from_dict(flexible(disk=True, drive={"kind": "speed", "initial_speed": top_speed},
                                         run={"cutoff_ratio": ratio, "completeness_tolerance": 1.0}) | {
        "disk": [{"z": 0.9, "mass": 2.0, "polar_inertia": 0.2, "diametral_inertia": 0.1}]})
    return case, build_model(case)


def test_modes_below_counts_the_backward_whirl_that_gyroscopics_lower(flexible):
    """At rest the third pair is at 820 rad/s; at 500 rad/s its backward whirl is at 673, forward at 1039.

    Independent check: the Campbell diagram's tracked frequencies at both speeds.
    """
    _, model = heavy_disk_rotor(flexible, 500.0)
    frequencies = campbell(model, [0.0, 500.0], 8).frequency
    cutoff = 750.0
    assert np.sum(frequencies[0] <= cutoff) == 4 and np.sum(frequencies[1] <= cutoff) == 5
    assert modes_below(model, cutoff, 0.0) == 4
    assert modes_below(model, cutoff, 500.0) == 5
    basis = modal_basis(model, 5000.0)
    assert modes_below(model, cutoff, 500.0, basis) == 5


def test_modal_basis_keeps_the_mode_gyroscopics_bring_below_the_cutoff_and_whole_pairs(flexible):
    """Cutoff 1.5 x 500 = 750 rad/s: 4 modes at rest, 5 at 500 rad/s, completed to the degenerate pair: 6."""
    case, model = heavy_disk_rotor(flexible, 500.0)
    assert choose_formulation(case, model, (0.0, 500.0)).dynamics.size == 6
    assert modal_basis(model, 750.0).shape[1] == 4
    assert modal_basis(model, 750.0, min_modes=3).shape[1] == 4  # never half a pair
    lone = case_from_dict(flexible(disk=False, kyy=2e5))  # anisotropic: the planes split, no pairs
    assert modal_basis(build_model(lone), 1.0, min_modes=3).shape[1] == 3
