"""The linear steady 1X response, its resistive torque and the run-up prediction.

Truths: the Jeffcott closed forms (tests/rotors.py), an explicit time-domain reconstruction of
the orbits, bearing forces and dissipated power, and full nonlinear runs (`run_case`).
docs/verification.md, sect. 12, lists the measured numbers."""

import h5py
import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from rotors import PAPER_CASE, SOMMERFELD, jeffcott_response
from rotorsweep.analysis.harmonic import orbit_axes, tracked_1x
from rotorsweep.analysis.response import steady_whirl
from rotorsweep.rotor.case import case_from_dict, load_case
from rotorsweep.rotor.model import build_model
from rotorsweep.simulation.response_io import (
    compute_response,
    summary,
)
from rotorsweep.simulation.runup import run_case


def closed_form_peak(f, rotor):
    best = minimize_scalar(lambda w: -f(w), bounds=(0.8 * rotor.omega, 1.2 * rotor.omega), method="bounded",
                           options={"xatol": 1e-12})
    return float(best.x), float(f(best.x))


# --- the Jeffcott rotor against its closed forms -------------------------------------------------


@pytest.mark.parametrize("zeta", [0.01, 0.05])
def test_jeffcott_orbit_and_resistive_torque_are_the_closed_forms(jeffcott, zeta):
    """Radius ``m_u eps W^2 / |k - M W^2 + i c W|`` and ``T_res = c W A^2`` at every grid speed, within 1e-4.

    1e-4 is the shaft's flexibility (2e6 x stiffer than the bearings) and mass (0.5 %) that the
    one-DOF forms leave out.  Isotropic bearings: circular orbits (minor = major).
    """
    rotor = jeffcott(zeta=zeta)
    _, result = jeffcott_response(rotor)
    w = result.whirl
    centre = 1  # the disk's node (0-based) of the 2-element shaft
    np.testing.assert_allclose(w.major[:, centre], rotor.steady_radius(w.speed), rtol=1e-4)
    np.testing.assert_allclose(w.minor[:, centre], w.major[:, centre], rtol=1e-9)
    np.testing.assert_allclose(w.resistive_torque, rotor.resistive_torque(w.speed), rtol=1e-4)
    assert w.speed.size > 300  # the refinement around the critical speed was added
    assert np.diff(w.speed).min() > 0


@pytest.mark.parametrize("zeta", [0.01, 0.05])
def test_jeffcott_peaks_amplification_factor_and_pass_torque(jeffcott, zeta):
    """Per critical: the peaks and half-power points of the closed form, and their asymptotics in zeta.

    Derived (docs/verification.md, sect. 12): with r = W/omega, ``T_res = 2 zeta k eps_eff^2 r^5 /
    ((1 - r^2)^2 + 4 zeta^2 r^2)``, whose maximum is ``k eps_eff^2 / (2 zeta) (1 + 9/4 zeta^2 + O(zeta^4))``
    at ``r = 1 + 3/2 zeta^2``; the orbit peaks at ``eps_eff / (2 zeta) (1 + zeta^2/2)``; the
    half-power method gives ``AF = (1 - 4 zeta^2) / (2 zeta)``.  The pass torque is the peak plus
    the Coulomb load.
    """
    rotor = jeffcott(zeta=zeta)
    load = 2e-4
    result = jeffcott_response(rotor, {"kind": "torque", "torque": 1e-3, "load_torque": load})[1]
    (r,) = result.resonances
    node = r.peak_node
    assert node == 1
    peak_speed, peak = closed_form_peak(rotor.steady_radius, rotor)
    level = peak / np.sqrt(2.0)
    low = brentq(lambda s: rotor.steady_radius(s) - level, 0.5 * rotor.omega, peak_speed)
    high = brentq(lambda s: rotor.steady_radius(s) - level, peak_speed, 1.5 * rotor.omega)
    assert r.peak_amplitude[node] == pytest.approx(peak, rel=1e-4)
    assert r.peak_speed[node] == pytest.approx(peak_speed, rel=1e-5)
    np.testing.assert_allclose(r.half_power[node], [low, high], rtol=1e-5)
    assert r.amplification_factor[node] == pytest.approx(peak_speed / (high - low), rel=1e-3)
    assert r.amplification_factor[node] == pytest.approx((1 - 4 * zeta**2) / (2 * zeta), rel=1e-3)
    assert r.peak_amplitude[node] == pytest.approx(rotor.eps_eff / (2 * zeta) * (1 + zeta**2 / 2), rel=2e-4)

    torque_speed, torque_peak = closed_form_peak(rotor.resistive_torque, rotor)
    asymptotic = rotor.stiffness * rotor.eps_eff**2 / (2 * zeta) * (1 + 9 / 4 * zeta**2)
    print(f"measured: zeta {zeta}: T_res peak {r.resistive_torque_peak:.6e} N m, closed form {torque_peak:.6e}, "
          f"asymptotic {asymptotic:.6e}; AF {r.amplification_factor[node]:.4f}, 1/(2 zeta) {1 / (2 * zeta):.4f}")
    assert r.resistive_torque_peak == pytest.approx(torque_peak, rel=1e-4)
    assert r.resistive_torque_peak_speed == pytest.approx(torque_speed, rel=1e-5)
    assert r.resistive_torque_peak == pytest.approx(asymptotic, rel=1e-4 + zeta**3)
    assert r.pass_torque == pytest.approx(torque_peak + load, rel=1e-4)


def test_separation_margin_is_relative_to_the_operating_speed(jeffcott):
    rotor = jeffcott(zeta=0.02)
    operating = 1.3 * rotor.omega
    _, result = jeffcott_response(rotor, operating_speed=operating)
    (r,) = result.resonances
    expected = 100 * (operating - r.peak_speed[r.peak_node]) / operating
    assert r.separation_margin(operating) == pytest.approx(expected, rel=1e-12)
    assert 22.9 < expected < 23.1
    assert summary(result)["criticals"][0]["separation_margin"] == pytest.approx(expected)


# --- the prediction against run-ups --------------------------------------------------------------


@pytest.mark.parametrize("fraction", [0.5, 1.25])
def test_prediction_matches_the_run_below_and_above_the_pass_torque(jeffcott, simulate, fraction):
    """Torque drive of ``fraction`` x the predicted pass torque from 20 rad/s (the setup of test_passage.py).

    Below (0.5) the prediction is ``captured`` at critical 1 at the run's final speed (within 0.1 %:
    the run is judged over 5 revolutions of a slowly settling spin); above (1.25) both pass.  The
    unbalance factor that is just captured is ``sqrt(fraction)``: T_res scales with its square.
    """
    rotor = jeffcott(**SOMMERFELD)
    probe = rotor.case({"kind": "torque", "torque": 1.0, "initial_speed": 20.0}, {"duration": 4.0},
                       response={"max_speed": 3.0 * rotor.omega})
    (r,) = compute_response(case_from_dict(probe)).resonances
    torque = fraction * r.pass_torque
    case = rotor.case({"kind": "torque", "torque": torque, "initial_speed": 20.0},
                      {"duration": 6.0 if fraction < 1 else 4.0, "rtol": 1e-8},
                      verdict={"capture_revolutions": 5.0}, response={"max_speed": 3.0 * rotor.omega})
    result = compute_response(case_from_dict(case))
    prediction = result.prediction
    assert result.capture_scale[0] == pytest.approx(np.sqrt(fraction), rel=1e-3)
    res = simulate(case)
    verdict = res.summary.verdict
    print(f"measured: {fraction} x pass torque {r.pass_torque:.5g} N m: predicted {prediction.outcome} "
          f"{prediction.captured_speed:.5f} rad/s, run {res.summary.outcome} {verdict.final_speed:.5f} rad/s")
    assert prediction.outcome == res.summary.outcome
    if fraction < 1:
        balance = brentq(lambda w: float(rotor.resistive_torque(w)) - torque, 0.3 * rotor.omega, rotor.omega)
        assert prediction.captured_index == verdict.captured_index == 1
        assert prediction.captured_speed == pytest.approx(balance, rel=1e-4)
        assert prediction.captured_speed == pytest.approx(verdict.final_speed, rel=1e-3)
    else:
        assert prediction.captured_index == 0 and np.isnan(prediction.captured_speed)


@pytest.mark.parametrize("fraction", [0.995, 1.005])
def test_slow_passage_rule_against_the_run_given_time(jeffcott, simulate, fraction):
    """Torque just below and above the pass torque, 6 s: both runs end creeping in the band and the
    tail-slope rule calls them ``captured``.  Weighed against the steady balance, 0.995 stays captured
    (the net torque reaches zero ahead) and 1.005 becomes ``slow``, with a margin of at least the
    0.5 % of the pass torque it has at the peak of ``T_res``.  Given 6 s + 3 x its quasi-static time
    to pass, the slow one passes; the time it takes is above the quasi-static estimate (the whirl lags
    behind the rising speed) by less than 1.6 x."""
    rotor = jeffcott(**SOMMERFELD)
    probe = rotor.case({"kind": "torque", "torque": 1.0, "initial_speed": 20.0}, {"duration": 4.0},
                       response={"max_speed": 3.0 * rotor.omega})
    (r,) = compute_response(case_from_dict(probe)).resonances

    def case(duration):
        return rotor.case({"kind": "torque", "torque": fraction * r.pass_torque, "initial_speed": 20.0},
                          {"duration": duration, "rtol": 1e-8}, verdict={"capture_revolutions": 5.0})

    short = simulate(case(6.0), "short.h5").summary.verdict
    balance = short.balance
    print(f"measured: {fraction} x pass torque, 6 s: {short.outcome} at {short.final_speed:.4f} rad/s, "
          f"margin {balance.margin:.3e} N m, quasi-static time to pass {balance.time_to_pass:.3f} s")
    assert balance.index == 1 and balance.resistance == "linear"
    if fraction < 1:
        assert short.outcome == "captured" and balance.margin < 0
        return
    assert short.outcome == "slow" and short.captured_index is None
    assert balance.margin >= 0.98 * (fraction - 1) * r.pass_torque  # at least the margin at the peak of T_res
    run = simulate(case(6.0 + 3.0 * balance.time_to_pass), "long.h5")
    reached = float(run.t[np.argmax(run.speed >= balance.top)])
    print(f"measured: reaches the band top after {reached - 6.0:.3f} s more, "
          f"{(reached - 6.0) / balance.time_to_pass:.3f} x the estimate")
    assert run.summary.outcome == "passed"
    assert 1.0 < (reached - 6.0) / balance.time_to_pass < 1.6


def test_criticals_out_of_reach_are_not_captured(jeffcott):
    """A weak drive whose nominal speed stays below the critical in ``run.duration``: nothing in reach."""
    rotor = jeffcott(**SOMMERFELD)
    case = rotor.case({"kind": "torque", "torque": 1e-4, "initial_speed": 20.0}, {"duration": 0.5},
                      response={"max_speed": 3.0 * rotor.omega})
    result = compute_response(case_from_dict(case))
    assert not result.within_reach.any()
    assert result.prediction.outcome == "passed"


def test_motor_prediction_is_the_intersection_with_the_closed_form(jeffcott):
    """A motor line ``T = T_s (1 - W/W_0)`` meets ``c W A^2 + T_load`` on its rising flank: the brentq root."""
    rotor = jeffcott(**SOMMERFELD)
    stall, no_load, load = 0.02, 60.0, 1e-3
    case = rotor.case({"kind": "motor", "stall_torque": stall, "no_load_speed": no_load, "initial_speed": 5.0,
                       "load_torque": load}, {"duration": 20.0}, response={"max_speed": 3.0 * rotor.omega})
    prediction = compute_response(case_from_dict(case)).prediction
    balance = brentq(lambda w: stall * (1 - w / no_load) - load - float(rotor.resistive_torque(w)),
                     5.0, rotor.omega)
    assert prediction.outcome == "captured" and prediction.captured_index == 1
    assert prediction.captured_speed == pytest.approx(balance, rel=1e-4)


def test_prescribed_speed_is_never_captured_and_no_drive_torque_gives_no_prediction(jeffcott):
    rotor = jeffcott(**SOMMERFELD)
    _, prescribed = jeffcott_response(rotor, {"kind": "speed", "initial_speed": 1.0, "acceleration": 10.0})
    assert prescribed.prediction.outcome == "passed" and prescribed.within_reach.all()
    assert np.isnan(prescribed.drive_torque).all() and np.isnan(prescribed.capture_scale).all()
    _, undriven = jeffcott_response(rotor, {"kind": "torque"})
    assert undriven.prediction is None and summary(undriven)["prediction"] is None
    assert undriven.resonances[0].pass_torque == pytest.approx(prescribed.resonances[0].pass_torque)


# --- the linear response against the nonlinear transient -----------------------------------------


@pytest.mark.parametrize("speed", [120.0, 250.0])
def test_constant_speed_run_of_the_paper_rotor_settles_onto_the_steady_response(tmp_path, speed):
    """The paper rotor at order 2, prescribed constant speed, dampers 200 N s/m (zeta >= 0.1 settles in 0.6 s).

    The 1X orbit fitted over the last revolutions (``tracked_1x``) matches the response's complex
    amplitudes at every node within 0.5 % of the largest orbit, and the bearing loads within 0.5 %.
    """
    damping = [f"bearing.{b}.{c}=200.0" for b in (0, 1) for c in ("cxx", "cyy")]
    case = load_case(PAPER_CASE, ["model.order=2", f'drive={{kind = "speed", initial_speed = {speed!r}}}',
                                  "run.duration=0.6", f"run.output_rate={20 * speed / (2 * np.pi)}",
                                  "run.rtol=1e-9", "run.atol=1e-12", f"response.speeds=[{speed}]", *damping])
    summary_ = run_case(case, tmp_path / "run.h5")
    assert summary_.outcome == "passed"
    with h5py.File(tmp_path / "run.h5") as f:
        t, angle = f["time"][()], f["spin/angle"][()]
        u, v = f["response/u"][()], f["response/v"][()]
        fx, fy = f["bearing/force_x"][()], f["bearing/force_y"][()]
    at = t[-1] - 4 * 2 * np.pi / speed
    fitted_u, fitted_v, fitted_fx, fitted_fy = (tracked_1x(t, angle, x, at, revolutions=3) for x in (u, v, fx, fy))
    w = compute_response(case).whirl
    row = int(np.flatnonzero(w.speed == speed)[0])
    scale = w.major[row].max()
    orbit_error = orbit_axes(fitted_u - w.u[row], fitted_v - w.v[row])[0].max() / scale
    force, load = w.bearing_force[row], w.bearing_load[row]
    force_error = np.abs(orbit_axes(fitted_fx, fitted_fy)[0] - load).max() / load.max()
    force_vector_error = orbit_axes(fitted_fx - force[:, 0], fitted_fy - force[:, 1])[0].max() / load.max()
    print(f"measured: paper rotor at {speed} rad/s: orbit error {orbit_error:.1e}, bearing load {force_error:.1e}")
    assert orbit_error < 5e-3
    assert force_error < 5e-3 and force_vector_error < 5e-3


# --- anisotropic and cross-coupled bearings ------------------------------------------------------


def test_anisotropic_orbits_forces_and_dissipation_match_a_time_domain_reconstruction(flexible):
    """kyy = 1.5 kxx and cross-coupled kxy = -kyx = 2e4 N/m: elliptic orbits with a backward part.

    Truth: ``x(psi) = Re(X e^{i psi})`` sampled over a revolution; the semi-axes are the largest and
    smallest distance from the centre, the bearing load the largest ``|Bearings.forces|``, and the
    resistive torque the mean of ``x_d' (C x_d + K_skew x)`` over the revolution divided by W.
    """
    model = build_model(case_from_dict(flexible(kyy=1.5e5, kxy=2e4, angle=0.7, unbalance_z=0.6)))
    speeds = np.array([120.0, 200.0, 400.0])
    w = steady_whirl(model, speeds)
    psi = np.linspace(0.0, 2 * np.pi, 4096, endpoint=False)
    rotation = np.exp(1j * psi)
    skew = 0.5 * (model.stiffness - model.stiffness.T)
    for k, speed in enumerate(speeds):
        x = np.real(w.x[k][:, None] * rotation)  # (dofs, samples)
        xd = np.real(1j * speed * w.x[k][:, None] * rotation)
        radius = np.hypot(x[0::4], x[1::4])  # (nodes, samples)
        sampling = 1e-6 * w.major[k].max()  # (2 pi / 4096)^2 / 2 of the orbit: the samples miss the extremes
        np.testing.assert_allclose(w.major[k], radius.max(axis=1), rtol=0, atol=sampling)
        np.testing.assert_allclose(w.minor[k], radius.min(axis=1), rtol=0, atol=sampling)
        backward = 0.5 * np.abs(w.u[k] - 1j * w.v[k])
        assert backward.max() > 0.05 * w.major[k].max()
        force = model.bearings.forces(x, xd)  # (2, samples, bearings)
        np.testing.assert_allclose(w.bearing_load[k], np.hypot(force[0], force[1]).max(axis=0), rtol=1e-6)
        assert w.minor[k].min() < 0.5 * w.major[k].max()  # elliptic, not circular
        power = np.einsum("is,is->s", xd, model.damping @ xd + skew @ x).mean()
        assert w.resistive_torque[k] == pytest.approx(power / speed, rel=1e-9)
    assert np.abs(skew).max() > 0


def test_banded_solve_of_a_large_model_is_the_dense_solve(flexible):
    """40 elements (164 DOFs, bandwidth 7): the band-storage path against ``harmonic.steady_response``.

    Within 1e-7 of the largest amplitude: both solves round to about ``cond(Z) eps``, and the 40-element
    shaft's stiffness makes ``cond(Z)`` up to 2e7 (measured difference 2e-9).
    """
    from rotorsweep.analysis.harmonic import bandwidth, response_function, steady_response

    model = build_model(case_from_dict(flexible(elements=40, kyy=1.5e5, kxy=2e4, angle=0.3)))
    assert bandwidth(model.stiffness, model.damping, model.gyroscopic, model.mass) == 7
    speeds = np.linspace(10.0, 1500.0, 40)
    dense = steady_response(model, speeds)
    banded = response_function(model)(speeds)
    scale = np.abs(dense).max(axis=1, keepdims=True)
    assert np.max(np.abs(banded - dense) / scale) < 1e-7
