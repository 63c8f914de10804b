"""`rotorsweep response`: the linear steady 1X response, its resistive torque and the run-up prediction.

Truths: the Jeffcott closed forms (tests/conftest.py), an explicit time-domain reconstruction of
the orbits, bearing forces and dissipated power, and full nonlinear runs (`run_case`).
docs/verification.md, sect. 12, lists the measured numbers.
"""

import json

import h5py
import numpy as np
import pytest
from conftest import PAPER_CASE
from scipy.optimize import brentq, minimize_scalar
from typer.testing import CliRunner

from rotorsweep import cli
from rotorsweep.case import case_from_dict, load_case
from rotorsweep.harmonic import orbit_axes, tracked_1x
from rotorsweep.model import build_model
from rotorsweep.response import steady_whirl
from rotorsweep.response_io import (
    compute_response,
    read_response,
    summary,
    write_response,
)
from rotorsweep.runup import run_case

SOMMERFELD = {"zeta": 0.1, "unbalance_mass": 0.1, "eccentricity": 0.05, "polar_inertia": 0.001,
              "diametral_inertia": 0.0005}  # as tests/test_runup.py, sect. 5
runner = CliRunner()


def jeffcott_response(rotor, drive=None, **response):
    case = rotor.case(drive or {"kind": "torque", "torque": 1e-3}, {"duration": 6.0},
                      response={"max_speed": 3.0 * rotor.omega, "points": 300, **response})
    return case, compute_response(case_from_dict(case))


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
    """Torque drive of ``fraction`` x the predicted pass torque from 20 rad/s (the setup of tests/test_runup.py).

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
    0.5 % of the pass torque it has at the peak of ``T_res``.  Given 6 s + 3 x its quasi-static time to pass, the slow one passes; the time it takes is
    above the quasi-static estimate (the whirl lags behind the rising speed) by less than 1.6 x."""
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


# --- files and command line ----------------------------------------------------------------------


def test_file_round_trip_units_and_netcdf_dimensions(tmp_path, jeffcott):
    xr = pytest.importorskip("xarray")
    case, result = jeffcott_response(jeffcott(zeta=0.02), operating_speed=40.0)
    path = tmp_path / "response.h5"
    write_response(path, case_from_dict(case), result)
    back = read_response(path)
    np.testing.assert_array_equal(back.speed, result.whirl.speed)
    np.testing.assert_array_equal(back.u, result.whirl.u)
    np.testing.assert_array_equal(back.amplitude, result.whirl.major)
    assert back.criticals["pass_torque"][0] == result.resonances[0].pass_torque
    assert (back.prediction.outcome, back.prediction.captured_index) == ("passed", 0)
    assert np.isnan(back.prediction.captured_speed) and back.operating_speed == 40.0
    with h5py.File(path) as f:
        assert f.attrs["kind"] == "response"
        datasets = []
        f.visititems(lambda name, obj: datasets.append((name, obj)) if isinstance(obj, h5py.Dataset) else None)
        missing = [name for name, ds in datasets if "units" not in ds.attrs]
        assert not missing
        assert f["bearing_load"].attrs["units"] == "N" and f["resistive_torque"].attrs["units"] == "N m"
    root = xr.open_dataset(path, engine="h5netcdf")
    assert root["amplitude"].dims == ("speed", "node")
    assert root["bearing_load"].dims == ("speed", "bearing_number")
    criticals = xr.open_dataset(path, engine="h5netcdf", group="criticals")
    assert criticals["node_amplification_factor"].dims == ("critical", "node")
    assert criticals["separation_margin"].attrs["units"] == "%"


def test_cli_json_has_every_key(tmp_path, jeffcott):
    import tomli_w

    rotor = jeffcott(zeta=0.05)
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(rotor.case({"kind": "torque", "torque": 1e-3}, {"duration": 6.0})))
    out = tmp_path / "r.h5"
    result = runner.invoke(cli.app, ["response", str(path), "-o", str(out), "--json", "--set",
                                     f"response.max_speed={3 * rotor.omega}", "--set", "response.points=50"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert set(data) == {"speeds", "nodes", "amplitude", "bearing_load", "resistive_torque", "criticals",
                         "prediction", "nonlinear"}
    assert data["nonlinear"] is None  # response.nonlinear = false
    n = len(data["speeds"])
    assert data["nodes"] == [1, 2, 3]
    assert np.shape(data["amplitude"]) == (n, 3) and np.shape(data["bearing_load"]) == (n, 2)
    assert len(data["resistive_torque"]) == n
    (critical,) = data["criticals"]
    assert {"index", "speed", "peak_speed", "peak_amplitude", "peak_node", "amplification_factor",
            "separation_margin", "resistive_torque_peak", "pass_torque"} <= set(critical)
    assert critical["index"] == 1 and critical["peak_node"] == 2
    assert set(data["prediction"]) == {"outcome", "captured_index", "captured_speed"}
    assert out.is_file()


@pytest.mark.parametrize(
    "overrides, fragment",
    [
        (["response.points=1"], "response.points"),
        (["response.speeds=[100.0, -5.0]"], "response.speeds.1"),
        (["response.max_speed=100.0", "response.speeds=[100.0]"], "not both"),
        (["response.operating_speed=0"], "response.operating_speed"),
    ],
)
def test_cli_bad_input_is_one_error_line_and_exit_2(tmp_path, overrides, fragment):
    args = ["response", str(PAPER_CASE), "-o", str(tmp_path / "r.h5")]
    for item in overrides:
        args += ["--set", item]
    result = runner.invoke(cli.app, args)
    assert result.exit_code == cli.EXIT_INVALID
    assert result.stdout == ""
    assert result.stderr.startswith("error: ") and fragment in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "r.h5").exists()


def test_banded_solve_of_a_large_model_is_the_dense_solve(flexible):
    """40 elements (164 DOFs, bandwidth 7): the band-storage path against ``harmonic.steady_response``.

    Within 1e-7 of the largest amplitude: both solves round to about ``cond(Z) eps``, and the 40-element
    shaft's stiffness makes ``cond(Z)`` up to 2e7 (measured difference 2e-9).
    """
    from rotorsweep.harmonic import bandwidth, response_function, steady_response

    model = build_model(case_from_dict(flexible(elements=40, kyy=1.5e5, kxy=2e4, angle=0.3)))
    assert bandwidth(model.stiffness, model.damping, model.gyroscopic, model.mass) == 7
    speeds = np.linspace(10.0, 1500.0, 40)
    dense = steady_response(model, speeds)
    banded = response_function(model)(speeds)
    scale = np.abs(dense).max(axis=1, keepdims=True)
    assert np.max(np.abs(banded - dense) / scale) < 1e-7


# --- nonlinear steady whirl (order 4) ------------------------------------------------------------


def paper_nonlinear(*overrides: str):
    case = load_case(PAPER_CASE, ["response.nonlinear=true", "response.max_speed=400.0", *overrides])
    return case, compute_response(case)


def test_small_unbalance_nonlinear_branch_is_the_linear_response(tmp_path):
    """0.3 g on the paper rotor: the order-4 whirl is the linear one (the hardening goes like amplitude^2).

    Orbits within 1e-3 of the full linear response at the branch's speeds, no folds, and the
    branch's torque (the spin equation on the kept modes) within 2e-3 of the linear ``T_res``'s peak
    (measured 1.2e-3 on the flanks): the dropped modes' dissipation is not in the spin equation.
    """
    case, result = paper_nonlinear("unbalance.0.mass=3e-4")
    write_response(tmp_path / "r.h5", case, result)
    with h5py.File(tmp_path / "r.h5") as f:
        group = f["nonlinear/critical_2"]
        assert all("units" in group[name].attrs for name in group)
        assert group["amplitude"].shape == (group["speed"].size, 11)
    for r in result.nonlinear.resonances:
        linear = steady_whirl(build_model(load_case(PAPER_CASE, ["unbalance.0.mass=3e-4"])), r.branch.speed)
        scale = linear.major.max(axis=1)
        error = np.abs(r.amplitude - linear.major).max(axis=1) / scale
        assert error.max() < 1e-3, error.max()
        peak = linear.resistive_torque.max()
        np.testing.assert_allclose(r.branch.resistive_torque, linear.resistive_torque, rtol=0, atol=2e-3 * peak)
        assert r.branch.folds.size == 0 and r.branch.stable.all()
        assert r.branch.speed[0] == pytest.approx(0.85 * result.resonances[r.index - 1].speed)


def test_hardening_resonance_folds_and_a_constant_speed_run_lands_on_the_branch(tmp_path):
    """20 g with dampers of 8 N s/m: the 2nd critical's resonance leans right and folds twice.

    Between the folds the branch is unstable (the fold rule); a rising spin jumps down at the upper
    fold, a falling one up at the lower.  Below the lower fold the whirl is unique, and an order-4
    run at that constant speed settles on the branch's orbit within 1 %, which the linear response
    misses by more than 5 %.
    """
    damping = [f"bearing.{b}.{c}=8.0" for b in (0, 1) for c in ("cxx", "cyy")]
    result = paper_nonlinear("unbalance.0.mass=20e-3", *damping)[1]
    r = result.nonlinear.resonances[1]
    b = r.branch
    assert b.folds.size == 2
    assert r.jump_up_speed < r.jump_down_speed
    middle = slice(b.folds[0] + 1, b.folds[1])
    assert not b.stable[middle].any() and b.stable[: b.folds[0]].all() and b.stable[b.folds[1] + 1 :].all()
    assert r.peak[1] > 1.03 * result.resonances[1].speed

    speed = 0.97 * r.jump_up_speed
    rising = slice(0, b.folds[0])
    expected = np.interp(speed, b.speed[rising], r.amplitude[rising].max(axis=1))
    drive = f'drive={{kind = "speed", initial_speed = {speed}}}'
    run = load_case(PAPER_CASE, ["unbalance.0.mass=20e-3", *damping, drive, "run.duration=3.0",
                                 f"run.output_rate={20 * speed / (2 * np.pi)}"])
    run_case(run, tmp_path / "run.h5")
    with h5py.File(tmp_path / "run.h5") as f:
        t, angle, u, v = f["time"][()], f["spin/angle"][()], f["response/u"][()], f["response/v"][()]
    fitted = orbit_axes(*(tracked_1x(t, angle, x, t[-1] - 4 * 2 * np.pi / speed, revolutions=3) for x in (u, v)))[0]
    linear = steady_whirl(build_model(run), [speed]).major[0].max()
    print(f"measured: folds at {r.jump_up_speed:.2f} and {r.jump_down_speed:.2f} rad/s; at {speed:.2f} rad/s run "
          f"{fitted.max():.4e} m, branch {expected:.4e} m, linear {linear:.4e} m")
    assert fitted.max() == pytest.approx(expected, rel=1e-2)
    assert abs(linear / expected - 1) > 0.05


def test_nonlinear_prediction_is_the_captured_run_of_the_paper_rotor(tmp_path):
    """20 g, T = 0.1 N m (the paper's Fig. 19-20 case): the run is captured at the 2nd critical, held by the
    hardening just above it; the branch's torque predicts that speed within 0.1 %, the linear one 1 % low."""
    case, result = paper_nonlinear("unbalance.0.mass=20e-3", "run.duration=12.0")
    summary_ = run_case(case, tmp_path / "run.h5")
    predicted = result.nonlinear.prediction
    print(f"measured: 20 g: run {summary_.outcome} at {summary_.verdict.final_speed:.3f} rad/s; order-4 prediction "
          f"{predicted.captured_speed:.3f}, linear {result.prediction.captured_speed:.3f} rad/s")
    assert summary_.outcome == "captured" and summary_.verdict.captured_index == 2
    assert predicted.outcome == "captured" and predicted.captured_index == 2
    assert predicted.captured_speed == pytest.approx(summary_.verdict.final_speed, rel=1e-3)
    assert result.prediction.captured_speed < 0.995 * summary_.verdict.final_speed


@pytest.mark.slow
def test_slow_passage_at_order_4_is_weighed_on_the_hardening_branch(tmp_path):
    """4.2 g at the paper's 3rd critical, 25 s: with T = 0.1 N m the run is held (the order-4 branch's
    resistance exceeds the drive ahead), with 0.1005 N m it is still creeping through.  The linear
    resistance, lower by 1.5 % at its peak, would call both slow."""
    outcomes = {}
    for torque in (0.1, 0.1005):
        case = load_case(PAPER_CASE, ["unbalance.0.mass=4.2e-3", f"drive.torque={torque}", "run.duration=25.0"])
        verdict = run_case(case, tmp_path / f"{torque}.h5").verdict
        outcomes[torque] = verdict.outcome
        print(f"measured: 4.2 g, {torque} N m: {verdict.outcome} at {verdict.final_speed:.3f} rad/s, "
              f"margin {verdict.balance.margin:.2e} N m ({verdict.balance.resistance})")
        assert verdict.balance.index == 3 and verdict.balance.resistance == "nonlinear"
    assert outcomes == {0.1: "captured", 0.1005: "slow"}


def test_anisotropic_bearings_give_the_linear_answer_with_a_note():
    _, result = paper_nonlinear("bearing.0.kyy=1.5e5")
    assert result.nonlinear.resonances == [] and result.nonlinear.note.startswith("anisotropic")
    assert summary(result)["nonlinear"]["criticals"] == []


# --- plots -----------------------------------------------------------------------------------------


def test_bode_and_polar_plots_draw_the_file(tmp_path, jeffcott):
    pytest.importorskip("matplotlib")
    from rotorsweep.plots import plot_bode, plot_polar

    case, result = jeffcott_response(jeffcott(zeta=0.05))
    path = tmp_path / "response.h5"
    write_response(path, case_from_dict(case), result)
    fig = plot_bode(read_response(path), node=2)
    amplitude_ax, phase_ax = fig.axes
    line = amplitude_ax.get_lines()[0]
    np.testing.assert_allclose(line.get_xdata(), result.whirl.speed)
    np.testing.assert_allclose(line.get_ydata(), 1e3 * result.whirl.major[:, 1])  # mm
    np.testing.assert_allclose(np.radians(phase_ax.get_lines()[0].get_ydata()) % (2 * np.pi),
                               result.whirl.phase[:, 1] % (2 * np.pi), atol=1e-9)
    import matplotlib.pyplot as plt

    _, ax = plt.subplots()
    assert plot_polar(read_response(path), node=2, ax=ax) is ax.figure
    curve = ax.get_lines()[0]
    np.testing.assert_allclose(curve.get_xdata() + 1j * curve.get_ydata(), 1e3 * result.whirl.u[:, 1])
    for kind, extra, code in (("bode", [], 0), ("polar", ["--node", "3"], 0), ("bode", ["--node", "9"], 2)):
        out = tmp_path / f"{kind}.png"
        run = runner.invoke(cli.app, ["plot", str(path), "--kind", kind, *extra, "-o", str(out)])
        assert run.exit_code == code, run.output
        assert code == 2 and "--node 9: the response has nodes 1..3" in run.stderr or out.stat().st_size > 1000
