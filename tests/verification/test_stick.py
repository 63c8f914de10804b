"""The Coulomb load torque holds the spin at rest (stick) and lets it go (release), exactly."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from rotors import PAPER_CASE, read_result
from rotorsweep.analysis.dynamics import reduce
from rotorsweep.analysis.reduction import modal_basis
from rotorsweep.analysis.transient import HELD, RunupProblem, integrate
from rotorsweep.rotor.case import case_from_dict, load_case
from rotorsweep.rotor.drive import SpinLoad
from rotorsweep.rotor.model import build_model
from rotorsweep.simulation.runup import run_case


def test_a_drive_below_the_coulomb_load_never_starts(tmp_path):
    """The issue's chatter case: 0.05 N m against 0.1 N m from rest is held, and costs a handful of steps."""
    case = load_case(PAPER_CASE, ["drive.torque=0.05", "drive.load_torque=0.1", "run.duration=0.5"])
    res = read_result(run_case(case, tmp_path / "held.h5"))
    assert res.summary.outcome == "stopped"
    assert res.summary.verdict.final_speed == 0.0 and res.summary.verdict.stop_time == 0.0
    assert np.all(res.speed == 0.0) and np.all(res.energy["drive_work"] == 0.0)
    print(f"measured: held at rest for 0.5 s: {res.summary.stats['nfev']} right-hand-side calls")
    assert res.summary.stats["nfev"] < 2000  # the unfixed chatter took 3.5 million


def test_a_run_down_stops_at_the_rigid_rotor_time_and_stays(tmp_path):
    """0 N m drive from 50 rad/s against 0.1 N m: stops at J w0 / T_L (within 0.5 %) and stays at rest."""
    case = load_case(PAPER_CASE, ["drive.torque=0.0", "drive.initial_speed=50.0", "drive.load_torque=0.1",
                                  "run.duration=1.2"])
    res = read_result(run_case(case, tmp_path / "down.h5"))
    expected = build_model(case).polar_inertia * 50.0 / 0.1
    stop = res.summary.verdict.stop_time
    print(f"measured: run-down stop at {stop:.5f} s, J w0 / T_L = {expected:.5f} s, "
          f"{res.summary.stats['nfev']} right-hand-side calls")
    assert res.summary.outcome == "stopped" and res.summary.verdict.final_speed == 0.0
    assert stop == pytest.approx(expected, rel=5e-3)
    assert np.all(res.speed[res.t > stop] == 0.0) and np.all(res.speed[res.t < stop] > 0.0)
    assert res.summary.stats["nfev"] < 20000  # the unfixed tail took 5.75 million
    ledger = res.energy["kinetic"] + res.energy["potential"]
    supplied = res.energy["drive_work"] - res.energy["load_work"] - res.energy["dissipated"]
    error = ledger - ledger[0] - supplied
    before, after = error[res.t < stop][-1], error[res.t > stop][0]
    print(f"measured: ledger: largest error {np.max(np.abs(error)):.1e} J of {ledger[0]:.2f} J, "
          f"change across the stop {after - before:.1e} J")
    assert np.max(np.abs(error)) < 1e-6 * ledger[0]  # the case's rtol
    assert abs(after - before) < 1e-8 * ledger[0]
    assert res.energy["load_work"][-1] == pytest.approx(0.1 * res.angle[-1], rel=1e-9)


@dataclass(frozen=True)
class RisingTorque:
    """Drive torque ``rate * t`` (N m) from rest: a soft start."""

    rate: float
    initial_speed: float = 0.0
    prescribed: bool = False
    states: int = 0
    breaks: tuple[float, ...] = ()

    def torque(self, t: float, speed: float) -> float:
        return self.rate * t


@pytest.mark.parametrize("coulomb", [0.00995, 0.01, 0.01005], ids=["before-a-chunk-end", "at-it", "after-it"])
@pytest.mark.parametrize("sign", [1, -1], ids=["forward", "backward"])
def test_a_held_spin_is_released_when_the_drive_exceeds_the_load(jeffcott, sign, coulomb):
    """Torque ``+-a t`` against ``T_L`` from rest: held to ``t* = T_L / a``, then ``w = +-a (t - t*)^2 / (2 J)``.

    ``t*`` is 2.5 ms before the chunk end at 0.5 s (also a sample), exactly at it (rounding decides in
    which chunk the release event falls), or 2.5 ms after it, before that chunk's first sample (an
    event before any sample of a solve once crashed the integration)."""
    model = build_model(case_from_dict(jeffcott(unbalance_mass=1e-6).case({"kind": "torque", "torque": 0.0})))
    dynamics = reduce(model, modal_basis(model, 100.0))
    rate = sign * 0.02
    problem = RunupProblem(dynamics, RisingTorque(rate), SpinLoad(coulomb))
    assert problem.initial_motion(0.0, problem.initial_state()) == HELD
    chunks = list(integrate(problem, 1.0, 100.0, 0.25, 1e-10, 1e-12, "DOP853"))
    t = np.concatenate([c.t for c in chunks])
    speed = np.concatenate([problem.split(c.y)[1][-1] for c in chunks])
    release = coulomb / abs(rate)
    expected = rate * np.clip(t - release, 0.0, None) ** 2 / (2.0 * model.polar_inertia)
    error = np.max(np.abs(speed - expected)) / np.max(np.abs(expected))
    print(f"measured: release at {release} s, speed error {error:.1e} of {np.max(np.abs(expected)):.2f} rad/s")
    assert np.all(speed[t <= release] == 0.0)
    assert error < 1e-6
    assert not chunks[-1].held


def test_a_drive_above_the_load_starts_at_once(jeffcott, tmp_path):
    """0.02 N m against 0.01 N m: the rigid rotor's ``w = (T - T_L) t / J`` from t = 0 (a tiny unbalance)."""
    rotor = jeffcott(unbalance_mass=1e-6)
    case = case_from_dict(rotor.case({"kind": "torque", "torque": 0.02, "load_torque": 0.01},
                                     run={"duration": 1.0, "rtol": 1e-10, "atol": 1e-12}))
    res = read_result(run_case(case, tmp_path / "start.h5"))
    expected = 0.01 * res.t / build_model(case).polar_inertia
    np.testing.assert_allclose(res.speed, expected, rtol=1e-7, atol=1e-9)
    assert res.summary.outcome != "stopped"
