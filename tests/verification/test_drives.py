"""Drives and loads verified: rigid-rotor run-ups against closed forms, the ledger, the controller.

The rotor is the Jeffcott rotor with a negligible unbalance (1 mg at 10 mm), so the spin obeys
``J w' = T(t, w) - T_L(w)`` with ``J`` the spin inertia; each closed form is written here."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

from rotors import read_result
from rotorsweep.rotor.case import case_from_dict
from rotorsweep.rotor.model import build_model
from rotorsweep.simulation.runup import run_case


def rigid_run(jeffcott, tmp_path, drive: dict, duration: float = 2.0, name: str = "run.h5", **run):
    """A run of the almost balanced Jeffcott rotor; returns (result, spin inertia J in kg m^2)."""
    case = case_from_dict(jeffcott(unbalance_mass=1e-6).case(
        drive, run={"duration": duration, "output_rate": 200.0, "rtol": 1e-10, "atol": 1e-12, **run}))
    return read_result(run_case(case, tmp_path / name)), build_model(case).spin_inertia


def kloss_time(speed, synchronous, breakdown_torque, breakdown_slip, inertia):
    """Rigid run-up time (s) to ``speed`` from rest under the Kloss curve with no load:
    ``J dw/dt = 2 T_b s s_b / (s^2 + s_b^2)`` with ``dw = -w_s ds`` integrates to
    ``J w_s / (2 T_b s_b) [(1 - s^2)/2 + s_b^2 ln(1/s)]``."""
    s = 1.0 - np.asarray(speed) / synchronous
    return inertia * synchronous / (2 * breakdown_torque * breakdown_slip) * (
        0.5 * (1 - s**2) + breakdown_slip**2 * np.log(1 / s))


def test_drive_inertia_adds_to_the_spin_inertia(jeffcott, tmp_path):
    """Constant torque: ``w = T t / (J_rotor + J_drive)``; J_drive = 3 x the rotor's slows it 4 x."""
    rotor, j_rotor = rigid_run(jeffcott, tmp_path, {"kind": "torque", "torque": 0.01}, name="a.h5")
    with_motor, j = rigid_run(jeffcott, tmp_path, {"kind": "torque", "torque": 0.01, "inertia": 3 * j_rotor},
                              name="b.h5")
    assert j == pytest.approx(4 * j_rotor)
    np.testing.assert_allclose(rotor.speed, 0.01 * rotor.t / j_rotor, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(with_motor.speed, 0.01 * with_motor.t / j, rtol=1e-7, atol=1e-9)
    ledger = with_motor.energy["kinetic"][-1]
    assert ledger == pytest.approx(0.5 * j * with_motor.speed[-1] ** 2, rel=1e-6)  # the motor's energy is in T


def test_induction_motor_runs_up_on_the_kloss_closed_form(jeffcott, tmp_path):
    """Kloss curve, w_s = 100 rad/s, T_b = 0.2 N m, s_b = 0.2, no load: t(w) in closed form."""
    drive = {"kind": "induction", "synchronous_speed": 100.0, "breakdown_torque": 0.2, "breakdown_slip": 0.2}
    res, j = rigid_run(jeffcott, tmp_path, drive, duration=3.0)
    moving = (res.t > 0.05) & (res.speed < 99.0)
    expected = kloss_time(res.speed[moving], 100.0, 0.2, 0.2, j)
    error = np.max(np.abs(expected - res.t[moving]))
    print(f"measured: Kloss run-up time error {error:.1e} s over {res.t[moving][-1]:.2f} s, final {res.speed[-1]:.4f}")
    assert error < 1e-6
    assert 99.0 < res.speed[-1] < 100.0  # approaches synchronous speed from below


def test_induction_motor_above_synchronous_speed_brakes(jeffcott, tmp_path):
    """Started at 1.2 w_s the generator branch (s < 0) decelerates the rotor toward w_s."""
    drive = {"kind": "induction", "synchronous_speed": 100.0, "breakdown_torque": 0.2, "breakdown_slip": 0.2,
             "initial_speed": 120.0}
    res, _ = rigid_run(jeffcott, tmp_path, drive, duration=3.0)
    assert np.all(np.diff(res.speed) < 0) and 100.0 < res.speed[-1] < 101.0


@pytest.mark.parametrize("points", [0, 2, 4], ids=["motor", "curve-extrapolated", "curve-interpolated"])
def test_linear_motor_and_the_torque_curve_of_a_straight_line(jeffcott, tmp_path, points):
    """``T = T_s (1 - w/w_0)``: the motor kind, and a table of that straight line (PCHIP reproduces it, and
    beyond the last point, 40 rad/s with 2 points, the last segment's slope continues):
    ``w = w_0 (1 - e^{-t T_s/(J w_0)})``."""
    stall, free = 0.2, 100.0
    if points:
        speeds = list(np.linspace(0.0, 40.0 if points == 2 else free, points))
        drive = {"kind": "curve", "speeds": speeds, "torques": [stall * (1 - w / free) for w in speeds]}
    else:
        drive = {"kind": "motor", "stall_torque": stall, "no_load_speed": free}
    res, j = rigid_run(jeffcott, tmp_path, drive, duration=3.0)
    expected = free * (1 - np.exp(-res.t * stall / (j * free)))
    np.testing.assert_allclose(res.speed, expected, rtol=1e-7, atol=1e-7)
    assert res.speed[-1] > 40.0


def test_quadratic_load_runs_to_the_tanh_closed_form(jeffcott, tmp_path):
    """``J w' = T - c w^2``: ``w = w_eq tanh(t c w_eq / J)`` with ``w_eq = sqrt(T / c)``."""
    torque, c = 0.01, 1e-6
    res, j = rigid_run(jeffcott, tmp_path, {"kind": "torque", "torque": torque, "load_quadratic": c}, duration=5.0)
    w_eq = math.sqrt(torque / c)
    np.testing.assert_allclose(res.speed, w_eq * np.tanh(res.t * c * w_eq / j), rtol=1e-7, atol=1e-8)
    with h5py.File(res.path) as f:
        np.testing.assert_allclose(f["spin/load_torque"][()], c * res.speed**2, rtol=1e-12)
        np.testing.assert_allclose(f["spin/drive_torque"][()], torque)


def test_viscous_load_with_a_soft_start(jeffcott, tmp_path):
    """``T = T0 min(1, t/t_r)`` against ``b w``: the linear ODE's closed form, ramp then step."""
    t0, tr, b = 0.01, 0.5, 2e-5
    res, j = rigid_run(jeffcott, tmp_path, {"kind": "torque", "torque": t0, "ramp_time": tr, "load_viscous": b})
    k = b / j
    ramp = lambda t: t0 / (tr * b) * (t - (1 - np.exp(-k * t)) / k)  # noqa: E731  w during the ramp
    end = ramp(tr)
    expected = np.where(res.t <= tr, ramp(res.t), t0 / b + (end - t0 / b) * np.exp(-k * (res.t - tr)))
    np.testing.assert_allclose(res.speed, expected, rtol=1e-7, atol=1e-8)


def test_trip_coasts_down_under_the_coulomb_load_and_stops(jeffcott, tmp_path):
    """0.02 N m against 0.005 N m until the trip at 1 s, then coasting: the speed falls at T_L / J and stops."""
    drive = {"kind": "torque", "torque": 0.02, "load_torque": 0.005, "trip_time": 1.0}
    res, j = rigid_run(jeffcott, tmp_path, drive, duration=4.5)  # the stop (4 s) well inside the run
    top = 0.015 / j
    stop = 1.0 + top * j / 0.005
    expected = np.where(res.t <= 1.0, 0.015 * res.t / j, np.maximum(top - 0.005 / j * (res.t - 1.0), 0.0))
    np.testing.assert_allclose(res.speed, expected, rtol=1e-7, atol=1e-6)
    assert res.summary.outcome == "stopped" and res.summary.verdict.stop_time == pytest.approx(stop, rel=1e-6)


def test_a_trip_meets_the_critical_going_up_and_going_down(jeffcott, tmp_path):
    """The unbalanced Jeffcott rotor up through its critical (31.5 rad/s) at 10 rad/s^2, tripped at 6 s,
    coasting down through it again at 5 rad/s^2 under a Coulomb load: two passages, up then down,
    each with its own peak, and the rotor stops."""
    rotor = jeffcott(zeta=0.05, unbalance_mass=0.01)
    case = case_from_dict(rotor.case({"kind": "torque", "torque": 0.03, "load_torque": 0.01, "trip_time": 6.0},
                                     run={"duration": 19.0}))
    summary = run_case(case, tmp_path / "trip.h5")
    report = summary.as_json()
    directions = [(c["index"], c["direction"], c["passed"]) for c in report["criticals"]]
    print(f"measured: trip passages {directions}, peaks {[c['peak_amplitude'] for c in report['criticals']]}")
    assert directions == [(1, "up", True), (1, "down", True)]
    up, down = report["criticals"]
    assert up["passage_time"] < 6.0 < down["passage_time"]
    assert up["peak_amplitude"] > 0 and down["peak_amplitude"] > 0
    assert summary.outcome == "stopped"


@pytest.mark.parametrize("drive", [
    {"kind": "motor", "stall_torque": 0.3, "no_load_speed": 400.0},
    {"kind": "induction", "synchronous_speed": 400.0, "breakdown_torque": 0.3, "breakdown_slip": 0.3},
    {"kind": "curve", "speeds": [0.0, 200.0, 400.0], "torques": [0.3, 0.25, 0.0]},
    {"kind": "controlled", "acceleration": 400.0, "target_speed": 300.0, "torque_limit": 0.5},
    {"kind": "torque", "torque": 0.3, "ramp_time": 0.2, "trip_time": 0.6},
], ids=["motor", "induction", "curve", "controlled", "soft-start-trip"])
def test_energy_ledger_closes_for_every_drive_and_load(simulate, flexible, drive):
    """Order 4, dampers, cross-coupled stiffness, all three loads, 1 s from 100 rad/s with a disk and a
    drive inertia: ``W_drive - W_load - W_diss = d(T + U)`` at every sample, and the drive work is
    the integral of the recorded drive torque times the speed."""
    case = flexible(elements=4, damping=20.0, kxy=2e3, order=4,
                    drive={**drive, "initial_speed": 100.0, "inertia": 0.01, "load_torque": 0.02,
                           "load_viscous": 1e-4, "load_quadratic": 1e-7},
                    run={"duration": 1.0, "output_rate": 2000.0, "rtol": 1e-9, "atol": 1e-11})
    res = simulate(case)
    e = res.energy
    stored = e["kinetic"] + e["potential"] - e["kinetic"][0] - e["potential"][0]
    error = np.max(np.abs(stored - (e["drive_work"] - e["load_work"] - e["dissipated"])))
    with h5py.File(res.path) as f:
        drive_torque, load_torque = f["spin/drive_torque"][()], f["spin/load_torque"][()]
    power = drive_torque * res.speed
    integrated = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(res.t))])
    scale = np.max(np.abs(e["drive_work"]))
    print(f"measured: ledger {drive['kind']}: error/drive work {error / scale:.1e}, "
          f"recorded torque vs work {np.max(np.abs(integrated - e['drive_work'])) / scale:.1e}")
    assert error < 1e-6 * scale
    jump = np.max(np.abs(np.diff(power))) * np.max(np.diff(res.t)) / 2  # the trapezoid's error at a trip
    assert np.max(np.abs(integrated - e["drive_work"])) < 1e-5 * scale + jump  # trapezoid at 2000 samples/s
    load_power = load_torque * res.speed
    load_work = np.concatenate([[0.0], np.cumsum(0.5 * (load_power[1:] + load_power[:-1]) * np.diff(res.t))])
    assert np.max(np.abs(load_work - e["load_work"])) < 1e-5 * e["load_work"][-1]


def test_a_huge_drive_inertia_reproduces_the_prescribed_ramp(simulate, flexible):
    """J_drive = 1e4 x the rotor's and T = a J: the spin follows ``a t`` and the orbit is the prescribed
    ramp's, at every node within 0.2 % of its largest amplitude."""
    a = 400.0
    prescribed = simulate(flexible(elements=4, damping=200.0, order=2,
                                   drive={"kind": "speed", "initial_speed": 100.0, "acceleration": a},
                                   run={"duration": 0.5, "output_rate": 2000.0, "rtol": 1e-9, "atol": 1e-11}),
                          "prescribed.h5")
    rotor = flexible(elements=4, damping=200.0, order=2, drive={"kind": "torque", "torque": 1.0, "initial_speed": 100.0})
    j_rotor = build_model(case_from_dict(rotor)).spin_inertia
    j_drive = 1e4 * j_rotor
    heavy = simulate(flexible(elements=4, damping=200.0, order=2,
                              drive={"kind": "torque", "torque": a * (j_rotor + j_drive), "initial_speed": 100.0,
                                     "inertia": j_drive},
                              run={"duration": 0.5, "output_rate": 2000.0, "rtol": 1e-9, "atol": 1e-11}),
                     "heavy.h5")
    speed_error = np.max(np.abs(heavy.speed - prescribed.speed))
    scale = max(np.abs(prescribed.u).max(), np.abs(prescribed.v).max())
    orbit_error = max(np.abs(heavy.u - prescribed.u).max(), np.abs(heavy.v - prescribed.v).max()) / scale
    print(f"measured: huge inertia vs prescribed ramp: speed {speed_error:.1e} rad/s, orbit {orbit_error:.1e}")
    assert speed_error < 1e-3 and orbit_error < 2e-3


def test_controlled_drive_tracks_its_ramp_and_holds_the_target(jeffcott, tmp_path):
    """Rigid rotor, limit never reached: the feed-forward makes the speed follow the ramp exactly; it holds.
    The ramp ends at 1.5005 s, between two samples: the integration stops there and goes on from it."""
    drive = {"kind": "controlled", "acceleration": 20.0, "target_speed": 30.01, "torque_limit": 1.0}
    res, j = rigid_run(jeffcott, tmp_path, drive, duration=3.0)
    reference = np.minimum(20.0 * res.t, 30.01)
    error = np.max(np.abs(res.speed - reference))
    with h5py.File(res.path) as f:
        limited = f["spin/torque_limited"][()]
        torque = f["spin/drive_torque"][()]
    print(f"measured: controlled rigid tracking error {error:.1e} rad/s")
    assert error < 1e-6 and not limited.any()
    np.testing.assert_allclose(torque[res.t < 1.49], 20.0 * j, rtol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("limit_fraction, outcome", [(0.5, "captured"), (3.0, "passed")])
def test_controlled_drive_is_captured_when_its_limit_is_below_the_resonance_demand(
    simulate, jeffcott, limit_fraction, outcome
):
    """The Sommerfeld rotor of tests/verification/test_passage.py (zeta 0.1, 0.1 kg at 50 mm): peak resistive torque
    ``max c W A(W)^2``.  A 2 rad/s^2 ramp needs 0.004 N m for the rigid rotor, below both limits; with
    half the peak as the limit the spin tracks until the resonance demands more, then falls behind and
    is captured; with three times the peak it passes, tracking within ``peak / (J w_b)``."""
    rotor = jeffcott(zeta=0.1, unbalance_mass=0.1, eccentricity=0.05, polar_inertia=0.001, diametral_inertia=0.0005)
    speeds = np.linspace(1.0, 3 * rotor.omega, 4000)
    peak = float(np.max(rotor.resistive_torque(speeds)))
    drive = {"kind": "controlled", "acceleration": 2.0, "target_speed": 2.5 * rotor.omega,
             "torque_limit": limit_fraction * peak}
    res = simulate(rotor.case(drive, run={"duration": 30.0}))
    j = build_model(case_from_dict(rotor.case(drive))).spin_inertia
    with h5py.File(res.path) as f:
        limited = f["spin/torque_limited"][()].astype(bool)
    lag = np.max(np.abs(np.minimum(2.0 * res.t, 2.5 * rotor.omega) - res.speed))
    print(f"measured: controlled limit {limit_fraction} x {peak:.4f} N m: {res.summary.outcome}, "
          f"final {res.speed[-1]:.2f} rad/s, largest lag {lag:.2f} rad/s, limited {limited.mean():.0%} of the time")
    assert res.summary.outcome == outcome
    if outcome == "captured":
        early = res.t < 0.5 * rotor.omega / 2.0
        assert not limited[early].any() and np.max(np.abs(2.0 * res.t[early] - res.speed[early])) < 0.1
        assert limited[-1] and abs(res.speed[-1] / rotor.omega - 1) < 0.15
    else:
        assert not limited.any() and lag < peak / (j * 20.0)
