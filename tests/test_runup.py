"""`rotorsweep run` verified: steady orbits, accelerated passage, Sommerfeld capture, order 4 vs 2,
modal reduction, result files, the CLI, interrupts and solver failures, the paper case.

Every check is against an independent truth (frequency-domain solution, a one-DOF ODE written
here, stationary-phase asymptotics, the power balance, convergence); docs/verification.md lists
the truths, tolerances and measured numbers.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import h5py
import numpy as np
import pytest
import tomli_w
import xarray as xr
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar
from typer.testing import CliRunner

from rotorsweep import cli
from rotorsweep.case import case_from_dict, load_case
from rotorsweep.reduction import modal_basis
from rotorsweep.fem import U, V, dof
from rotorsweep.modal import campbell, modes_below
from rotorsweep.model import build_model
from rotorsweep.plan import choose_formulation
from rotorsweep.runup import run_case
from rotorsweep.transient import RunupProblem

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "cases" / "paper_table2.toml"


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


# --- 4. accelerated passage of a Jeffcott rotor -----------------------------------------------


def jeffcott_ode(rotor, initial_speed, acceleration, t):
    """``(M + m_u) z'' + c z' + k z = m_u eps (psi'^2 - i psi'') e^{i psi}``, ``z = u + i v``, from rest.

    ``psi = W0 t + a t^2 / 2``; DOP853 at rtol 1e-11.  Returns the orbit radius ``|z|`` at ``t``.
    """
    m, c, k = rotor.mass, rotor.damping, rotor.stiffness
    me = rotor.unbalance_mass * rotor.eccentricity

    def rhs(time, y):
        x, yy, xd, yd = y
        psi = initial_speed * time + 0.5 * acceleration * time**2
        w = initial_speed + acceleration * time
        force = me * (w**2 - 1j * acceleration) * np.exp(1j * psi)
        return [xd, yd, (force.real - c * xd - k * x) / m, (force.imag - c * yd - k * yy) / m]

    sol = solve_ivp(rhs, (0.0, t[-1]), [0.0, 0.0, 0.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-15, t_eval=t)
    return np.hypot(sol.y[0], sol.y[1])


def fresnel_envelopes(damping, u_max=6.0, s0=-60.0, points=600_001):
    """``H0(u) = int_-inf^u e^{-D(u-s)} e^{i pi s^2/2} ds`` and ``H1`` (same with a factor s), on a grid.

    Trapezoid rule on [s0, u_max] plus the integration-by-parts tail ``e^{...}/(D + i pi s0)`` below s0.
    For D = 0, H0 is the Fresnel integral ``C + 1/2 + i (S + 1/2)`` (checked in the test to 1e-6).
    """
    s = np.linspace(s0, u_max, points)
    phase = np.exp(1j * np.pi * s**2 / 2)
    envelopes = []
    for weight in (np.ones_like(s), s):
        g = np.exp(damping * (s - u_max)) * weight * phase
        tail = np.exp(damping * (s0 - u_max)) * weight[0] * phase[0] / (damping + 1j * np.pi * s0)
        integral = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1])) * (s[1] - s[0])]) + tail
        envelopes.append(integral * np.exp(-damping * (s - u_max)))
    return s, envelopes[0], envelopes[1]


def passage_asymptotics(rotor, acceleration, first_order):
    """Peak radius and the spin speed at the peak of a passage at ``acceleration`` (docs/verification.md).

    Leading order: ``|z| = eps_eff (w_d/2) sqrt(pi/a) |H0(u)|``, ``W = w_d + u sqrt(pi a)``, with the
    damping ``D = zeta w sqrt(pi/a)``.  ``first_order`` adds the O(sqrt(eta)) corrections: the growth of
    the forcing with W^2 (``2 sqrt(pi eta) H1``) and the non-resonant (backward) part
    ``eps_eff W^2 / (2 w_d (W + w_d)) e^{i pi u^2/2}``.
    """
    wd, eta = rotor.omega_d, acceleration / rotor.omega_d**2
    damping = rotor.zeta * rotor.omega * np.sqrt(np.pi / acceleration)
    s, h0, h1 = fresnel_envelopes(damping)
    speed = wd + s * np.sqrt(np.pi * acceleration)
    z = rotor.eps_eff * wd / 2j * np.sqrt(np.pi / acceleration) * h0
    if first_order:
        z = z + rotor.eps_eff * wd / 2j * np.sqrt(np.pi / acceleration) * 2 * np.sqrt(np.pi * eta) * h1
        z = z + rotor.eps_eff * speed**2 / (2 * wd * (speed + wd)) * np.exp(1j * np.pi * s**2 / 2)
    window = speed > 0.5 * wd
    best = np.argmax(np.abs(z[window]))
    return float(np.abs(z[window][best])), float(speed[window][best])


def test_fresnel_envelope_reduces_to_the_fresnel_integral():
    from scipy.special import fresnel

    s, h0, h1 = fresnel_envelopes(0.0)
    keep = s > -3
    sine, cosine = fresnel(s[keep])
    np.testing.assert_allclose(h0[keep], cosine + 0.5 + 1j * (sine + 0.5), atol=1e-6)
    np.testing.assert_allclose(h1[keep], np.exp(1j * np.pi * s[keep] ** 2 / 2) / (1j * np.pi), atol=5e-5)
    # the classic undamped numbers: max |H0| = 1.6556 at u = 1.2172
    assert np.max(np.abs(h0)) == pytest.approx(1.65556, abs=1e-4)
    assert s[np.argmax(np.abs(h0))] == pytest.approx(1.2172, abs=1e-3)


def test_speed_ramp_through_the_first_critical_matches_passage_theory(simulate, jeffcott):
    """Prescribed ramps a = 5 and 20 rad/s^2 (eta = a/w^2 = 0.005, 0.02) through w = 31.5 rad/s, zeta = 0.01.

    1. The FE run equals the one-DOF Jeffcott ODE integrated here: radius history within 1e-4 of the
       peak, peak within 1e-4, at the same sample.
    2. Peak and its speed against the stationary-phase (Fresnel) asymptotics: leading order within
       sqrt(eta) on the peak and 5 % on the speed lag W_peak - w_d; with the O(sqrt(eta)) corrections
       within 2 % and 3 %.  The undamped closed form 1.467 eps_eff / sqrt(eta) bounds the peak from above.
    3. The faster ramp peaks lower and later, by the ratio the asymptotics give (2 %).
    """
    rotor = jeffcott(zeta=0.01, unbalance_mass=0.01, eccentricity=0.01)
    start = 0.3 * rotor.omega
    peaks = {}
    for acceleration in (5.0, 20.0):
        duration = round(1.3 * rotor.omega / acceleration, 2)
        case = rotor.case({"kind": "speed", "initial_speed": start, "acceleration": acceleration},
                          {"duration": duration, "rtol": 1e-10, "atol": 1e-12, "output_rate": 200.0})
        res = simulate(case, f"ramp{acceleration:g}.h5")
        verdict = res.summary.verdict
        assert res.summary.outcome == "passed"
        np.testing.assert_allclose(verdict.criticals, [rotor.omega_d], rtol=1e-4)
        peak, peak_speed = float(verdict.peak_amplitude[0]), float(verdict.peak_speed[0])
        one_dof = jeffcott_ode(rotor, start, acceleration, res.t)
        i = np.argmax(one_dof)
        assert np.max(np.abs(res.radial - one_dof[:, None])) < 1e-4 * one_dof[i]
        assert peak == pytest.approx(one_dof[i], rel=1e-4)
        assert peak_speed == pytest.approx(start + acceleration * res.t[i], abs=1e-9)

        eta = acceleration / rotor.omega_d**2
        lead_peak, lead_speed = passage_asymptotics(rotor, acceleration, first_order=False)
        fo_peak, fo_speed = passage_asymptotics(rotor, acceleration, first_order=True)
        lag = peak_speed - rotor.omega_d
        print(f"measured: passage eta={eta:.4f}: FE/ODE peak {peak / one_dof[i] - 1:+.1e}, "
              f"FE/leading {peak / lead_peak - 1:+.4f} (lag {lag / (lead_speed - rotor.omega_d) - 1:+.4f}), "
              f"FE/first-order {peak / fo_peak - 1:+.4f} (lag {lag / (fo_speed - rotor.omega_d) - 1:+.4f}), "
              f"peak {peak:.4e} m at {peak_speed:.3f} rad/s")
        assert abs(peak / lead_peak - 1) < np.sqrt(eta)
        assert lag == pytest.approx(lead_speed - rotor.omega_d, rel=0.05)
        assert peak == pytest.approx(fo_peak, rel=0.02)
        assert lag == pytest.approx(fo_speed - rotor.omega_d, rel=0.03)
        assert peak < 1.4672 * rotor.eps_eff / np.sqrt(acceleration / rotor.omega**2)
        peaks[acceleration] = (peak, peak_speed, fo_peak)
    (slow, slow_speed, slow_theory), (fast, fast_speed, fast_theory) = peaks[5.0], peaks[20.0]
    assert fast < slow and fast_speed > slow_speed
    assert fast / slow == pytest.approx(fast_theory / slow_theory, rel=0.02)


# --- 5. Sommerfeld effect: capture below the peak resistive torque ------------------------------


SOMMERFELD = {"zeta": 0.1, "unbalance_mass": 0.1, "eccentricity": 0.05, "polar_inertia": 0.001,
              "diametral_inertia": 0.0005}


@pytest.mark.parametrize("fraction", [0.5, 0.8, 1.25, 2.0])
def test_torque_below_the_peak_resistive_torque_is_captured(simulate, jeffcott, fraction):
    """Torque drive of ``fraction`` x max_W c W A(W)^2 (the steady whirl's resistive torque) from 20 rad/s.

    Below it (0.5, 0.8) the run is ``captured`` at the first critical, at the speed where the
    resistive torque equals the drive torque on the rising side (within 0.1 %); above it (1.25, 2)
    the run ``passed``.  zeta = 0.1 and w = 31.4 rad/s let it settle in a few seconds.
    """
    rotor = jeffcott(**SOMMERFELD)
    best = minimize_scalar(lambda w: -rotor.resistive_torque(w), bounds=(0.5 * rotor.omega, 2 * rotor.omega),
                           method="bounded", options={"xatol": 1e-10})
    peak_torque, peak_speed = float(rotor.resistive_torque(best.x)), float(best.x)
    torque = fraction * peak_torque
    case = rotor.case({"kind": "torque", "torque": torque, "initial_speed": 20.0},
                      {"duration": 6.0 if fraction < 1 else 4.0, "rtol": 1e-8},
                      verdict={"capture_revolutions": 5.0})
    res = simulate(case)
    verdict = res.summary.verdict
    print(f"measured: Sommerfeld {fraction} x {peak_torque:.4g} N m: {res.summary.outcome}, "
          f"final speed {verdict.final_speed:.5f} rad/s")
    if fraction < 1:
        balance = brentq(lambda w: float(rotor.resistive_torque(w)) - torque, 0.3 * rotor.omega, peak_speed)
        assert res.summary.outcome == "captured"
        assert verdict.criticals == pytest.approx([rotor.omega_d], rel=1e-4)
        assert verdict.captured_index == verdict.index[0] == 1
        assert verdict.final_speed == pytest.approx(balance, rel=1e-3)
        assert abs(verdict.spin_acceleration) < 0.1 * verdict.nominal_acceleration
        print(f"measured:   predicted capture speed {balance:.5f} rad/s")
    else:
        assert res.summary.outcome == "passed"
        assert verdict.final_speed > 1.15 * verdict.criticals[0]


def test_overdamped_modes_are_not_critical_speeds(jeffcott):
    from rotorsweep.modal import critical_speeds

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


# --- 8. result files and the CLI -----------------------------------------------------------------


def small_case(jeffcott_class, duration=2.0):
    rotor = jeffcott_class(zeta=0.05, unbalance_mass=0.01, eccentricity=0.01)
    # 0.25 s chunks: the interrupt and failure tests need several chunks within 2 s
    return rotor.case({"kind": "torque", "torque": 0.05, "initial_speed": 20.0}, {"duration": duration, "chunk": 0.25})


def test_result_file_layout(tmp_path, jeffcott):
    """xarray opens the groups with dims (time, node); every dataset has units; root attributes."""
    case = case_from_dict(small_case(jeffcott))
    summary = run_case(case, tmp_path / "run.h5")
    path = tmp_path / "run.h5"
    assert summary.outcome == "passed" and path.is_file() and not (tmp_path / "run.h5.part").exists()
    response = xr.open_dataset(path, engine="h5netcdf", group="response")
    assert response["u"].dims == ("time", "node")
    assert set(response.data_vars) >= {"u", "v", "phi", "theta"}
    assert response.sizes["node"] == build_model(case).mesh.n_nodes
    assert response.sizes["time"] == round(case.run.duration * case.run.output_rate) + 1
    with xr.open_dataset(path, engine="h5netcdf") as root:  # the coordinates live at the root
        np.testing.assert_array_equal(root["node"].values, np.arange(1, response.sizes["node"] + 1))
        np.testing.assert_allclose(root["time"].values, np.arange(response.sizes["time"]) / case.run.output_rate)
        assert root["time"].attrs["units"] == "s"
        tree = xr.open_datatree(path, engine="h5netcdf", phony_dims="sort")  # ... a DataTree passes them down
        np.testing.assert_array_equal(tree["response"]["time"].values, root["time"].values)
        tree.close()
    assert response["u"].attrs["units"] == "m" and response["theta"].attrs["units"] == "rad"
    spin = xr.open_dataset(path, engine="h5netcdf", group="spin")
    energy = xr.open_dataset(path, engine="h5netcdf", group="energy")
    assert spin["speed"].dims == ("time",) and spin["speed"].attrs["units"] == "rad/s"
    assert set(energy.data_vars) == {"kinetic", "potential", "drive_work", "load_work", "dissipated"}
    assert all(energy[name].attrs["units"] == "J" for name in energy.data_vars)
    bearing = xr.open_dataset(path, engine="h5netcdf", group="bearing")
    assert bearing["force_x"].dims == ("time", "bearing_number") and bearing["force_y"].attrs["units"] == "N"
    verdict = xr.open_dataset(path, engine="h5netcdf", group="verdict")
    assert verdict["peak_bearing_load"].dims == ("passage",) and verdict["peak_bearing_load"].attrs["units"] == "N"
    np.testing.assert_array_equal(verdict["passage"].values, np.arange(1, verdict.sizes["passage"] + 1))
    np.testing.assert_array_equal(verdict["direction"].values, 1)
    for ds in (response, spin, energy, bearing, verdict):
        ds.close()
    missing = []
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: missing.append(name)
                     if isinstance(obj, h5py.Dataset) and "units" not in obj.attrs else None)
        assert not missing, missing
        for key in ("rotorsweep_version", "case", "outcome", "completeness"):
            assert key in f.attrs
        assert f.attrs["outcome"] == "passed"
        assert case_from_dict(tomllib.loads(f.attrs["case"])) == case


def write_case(path: Path, case: dict) -> Path:
    path.write_text(tomli_w.dumps(case), encoding="utf-8")
    return path


def test_cli_json_report(tmp_path, jeffcott):
    case_file = write_case(tmp_path / "case.toml", small_case(jeffcott))
    out = tmp_path / "out.h5"
    result = CliRunner().invoke(cli.app, ["run", str(case_file), "-o", str(out), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert {"outcome", "final_speed", "criticals", "captured"} <= set(report)
    assert report["outcome"] == "passed" and report["captured"] is None
    assert len(report["criticals"]) == 1
    critical = report["criticals"][0]
    assert set(critical) == {"index", "direction", "speed", "passed", "passage_time", "peak_amplitude", "peak_node",
                             "peak_speed", "peak_bearing_load", "peak_bearing"}
    assert critical["index"] == 1 and critical["passed"] is True and critical["peak_node"] in (1, 2, 3)
    assert critical["peak_bearing"] in (1, 2) and report["stop_time"] is None
    with h5py.File(out, "r") as f:
        assert report["final_speed"] == pytest.approx(float(f["spin/speed"][-1]))
        assert critical["peak_amplitude"] == pytest.approx(float(f["verdict/peak_amplitude"][0]))
        loads = np.hypot(f["bearing/force_x"][()], f["bearing/force_y"][()])
        assert critical["peak_bearing_load"] == pytest.approx(float(f["verdict/peak_bearing_load"][0]))
        assert critical["peak_bearing_load"] <= loads.max() * (1 + 1e-12)


def rotorsweep_command() -> list[str]:
    """The installed console script next to this interpreter (or on PATH)."""
    script = Path(sys.executable).with_name("rotorsweep")
    if script.exists():
        return [str(script)]
    import shutil

    found = shutil.which("rotorsweep")
    assert found, "the rotorsweep console script is not installed"
    return [found]


def test_cli_bad_input_exits_2_without_file_or_traceback(tmp_path, jeffcott):
    case_file = write_case(tmp_path / "case.toml", small_case(jeffcott))
    out = tmp_path / "bad.h5"
    proc = subprocess.run(
        [*rotorsweep_command(), "run", str(case_file), "-o", str(out), "--set", "run.duration=-1"],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 2
    assert "run.duration" in proc.stderr and "Traceback" not in proc.stderr + proc.stdout
    assert not out.exists() and not out.with_name(out.name + ".part").exists()


# --- 9. interrupt and solver failure -------------------------------------------------------------


def test_sigint_leaves_a_complete_interrupted_file(tmp_path, jeffcott):
    """SIGINT to a running `rotorsweep run` (60 s paper case): exit 130, a readable file, outcome interrupted."""
    # warm numba's on-disk cache, so that the subprocess integrates (not compiles) when the signal comes
    run_case(case_from_dict(small_case(jeffcott, duration=0.1)), tmp_path / "warm.h5")
    out = tmp_path / "long.h5"
    part = out.with_name(out.name + ".part")
    proc = subprocess.Popen(
        [*rotorsweep_command(), "run", str(PAPER), "-o", str(out), "--quiet", "--set", "run.duration=60"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        deadline = time.monotonic() + 60
        while not part.exists():
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no .part file appeared"
            time.sleep(0.05)
        time.sleep(1.0)
        assert proc.poll() is None, "the run ended before it could be interrupted"
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert out.is_file() and not part.exists()
    with h5py.File(out, "r") as f:
        assert f.attrs["outcome"] == "interrupted"
        assert "interrupt" in f.attrs["message"]
        assert 0 < f["time"][-1] < 60
        assert f["spin/speed"].shape == f["time"].shape
    with xr.open_dataset(out, engine="h5netcdf", group="response") as response:
        assert response.sizes["time"] > 1


def test_interrupt_during_a_file_append_still_leaves_a_file(tmp_path, jeffcott, monkeypatch):
    """The SIGINT of the test above, delivered at the one unlucky moment: between two dataset resizes."""
    from rotorsweep import results

    original, calls = results.RunWriter.append, []

    def interrupted_append(self, t, values):
        calls.append(t.size)
        if len(calls) == 3:
            self.f["time"].resize((self.samples + t.size,))  # append's first statement has run ...
            raise KeyboardInterrupt  # ... when the signal arrives
        original(self, t, values)

    monkeypatch.setattr(results.RunWriter, "append", interrupted_append)
    with pytest.raises(KeyboardInterrupt):
        run_case(case_from_dict(small_case(jeffcott)), tmp_path / "run.h5")
    with h5py.File(tmp_path / "run.h5", "r") as f:
        assert f.attrs["outcome"] == "interrupted"


@pytest.fixture
def nan_after_half_a_second(monkeypatch):
    """The right-hand side returns NaN for t > 0.5 s: the integrator cannot continue."""
    original = RunupProblem.rhs

    def failing(self, motion, tripped):
        rhs = original(self, motion, tripped)
        if self.dynamics.size == 0:  # the rigid rotor of the nominal speed
            return rhs
        return lambda t, y: np.full_like(y, np.nan) if t > 0.5 else rhs(t, y)

    monkeypatch.setattr(RunupProblem, "rhs", failing)


def test_solver_failure_gives_outcome_failed_and_a_file(tmp_path, jeffcott, nan_after_half_a_second):
    summary = run_case(case_from_dict(small_case(jeffcott)), tmp_path / "fail.h5")
    assert summary.outcome == "failed"
    assert "solver failed" in summary.message
    with h5py.File(tmp_path / "fail.h5", "r") as f:
        assert f.attrs["outcome"] == "failed" and f.attrs["message"] == summary.message
        assert 0.25 <= f["time"][-1] <= 0.5


def test_cli_solver_failure_exits_3_with_a_readable_file(tmp_path, jeffcott, nan_after_half_a_second):
    case_file = write_case(tmp_path / "case.toml", small_case(jeffcott))
    out = tmp_path / "fail.h5"
    result = CliRunner().invoke(cli.app, ["run", str(case_file), "-o", str(out), "--quiet"])
    assert result.exit_code == 3
    assert "solver failed" in result.stderr
    with xr.open_dataset(out, engine="h5netcdf", group="spin") as spin:
        assert spin.sizes["time"] > 1
    with h5py.File(out, "r") as f:
        assert f.attrs["outcome"] == "failed"


# --- 10. the paper case on a short run -----------------------------------------------------------


def test_paper_case_passes_the_first_two_critical_speeds_in_8_s(tmp_path):
    """cases/paper_table2.toml, run.duration = 8: 166 and 304 rad/s passed, each peak above its critical
    and below the next; the passages at the rigid rotor's times (T/J t) within 1 %."""
    from rotorsweep.modal import critical_speeds

    case = load_case(PAPER, ["run.duration=8"])
    summary = run_case(case, tmp_path / "paper.h5")
    verdict = summary.verdict
    forward = critical_speeds(build_model(case), 1500.0).forward  # includes the 3rd, ~1054 rad/s
    print(f"measured: paper 8 s: criticals {verdict.criticals}, peaks {verdict.peak_amplitude} m at "
          f"{verdict.peak_speed} rad/s, passages {verdict.passage_time} s, final {verdict.final_speed:.2f} rad/s")
    assert summary.outcome == "passed"
    np.testing.assert_allclose(verdict.criticals, [166.2, 304.1], rtol=2e-3)
    assert np.all(verdict.passed)
    following = forward[forward > verdict.criticals[-1] * 1.01][0]  # the next critical, not the same one
    upper = np.append(verdict.criticals[1:], following)
    assert np.all(verdict.peak_speed > verdict.criticals) and np.all(verdict.peak_speed < upper)
    acceleration = case.drive.torque / build_model(case).polar_inertia
    np.testing.assert_allclose(verdict.passage_time, verdict.criticals / acceleration, rtol=1e-2)
    assert verdict.final_speed == pytest.approx(8 * acceleration, rel=1e-2)


def test_run_critical_speeds_equal_the_modes_command(tmp_path):
    """The run file's critical speeds (found on a modal basis) agree with `rotorsweep modes` (full model)."""
    from rotorsweep.modal import critical_speeds

    case = load_case(PAPER, ["run.duration=25", "run.output_rate=100"])
    run_case(case, tmp_path / "run.h5")
    with h5py.File(tmp_path / "run.h5", "r") as f:
        forward, backward = f["critical_speeds/forward"][()], f["critical_speeds/backward"][()]
    full = critical_speeds(build_model(case), float(forward[-1]) * 1.01)
    np.testing.assert_allclose(forward, full.forward, rtol=1e-5)
    np.testing.assert_allclose(backward, full.backward[: backward.size], rtol=1e-5)
