"""Accelerated passage through a critical: the Fresnel envelope, passage theory, Sommerfeld capture."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from rotors import SOMMERFELD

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
        # zeta = 0.1: the critical is the peak of the orbit, w_n / sqrt(1 - 2 zeta^2), beside the crossing w_d
        assert verdict.criticals == pytest.approx([rotor.omega / np.sqrt(1 - 2 * rotor.zeta**2)], rel=1e-4)
        assert verdict.crossing == pytest.approx([rotor.omega_d], rel=1e-4)
        assert verdict.captured_index == verdict.index[0] == 1
        assert verdict.final_speed == pytest.approx(balance, rel=1e-3)
        assert abs(verdict.spin_acceleration) < 0.1 * verdict.nominal_acceleration
        print(f"measured:   predicted capture speed {balance:.5f} rad/s")
    else:
        assert res.summary.outcome == "passed"
        assert verdict.final_speed > 1.15 * verdict.criticals[0]
