"""The nonlinear steady response: the linear limit, the hardening branch and its run-up prediction."""

import h5py
import numpy as np
import pytest

from rotors import PAPER_CASE
from rotorsweep.analysis.harmonic import orbit_axes, tracked_1x
from rotorsweep.analysis.response import steady_whirl
from rotorsweep.rotor.case import load_case
from rotorsweep.rotor.model import build_model
from rotorsweep.simulation.response_io import (
    compute_response,
    summary,
    write_response,
)
from rotorsweep.simulation.runup import run_case

# --- nonlinear steady whirl (order 4) ------------------------------------------------------------


def paper_nonlinear(*overrides: str):
    case = load_case(PAPER_CASE, ["response.nonlinear=true", "response.max_speed=400.0", *overrides])
    return case, compute_response(case)


@pytest.mark.slow
def test_small_unbalance_nonlinear_branch_is_the_linear_response(tmp_path):
    """0.3 g on the paper rotor: the order-4 whirl is the linear one (the hardening goes like amplitude^2).

    Orbits within 1e-3 of the full linear response at the branch's speeds, no folds, and the
    branch's resistive torque, with the dropped modes' share of the dissipation, within 2e-4 of the
    linear ``T_res``'s peak (the kept modes' alone: 1.2e-3 on the flanks).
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
        np.testing.assert_allclose(r.resistive_torque, linear.resistive_torque, rtol=0, atol=2e-4 * peak)
        assert r.branch.folds.size == 0 and r.branch.stable.all()
        assert r.branch.speed[0] == pytest.approx(0.85 * result.resonances[r.index - 1].speed)


@pytest.mark.slow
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


@pytest.mark.slow
def test_nonlinear_prediction_is_the_captured_run_of_the_paper_rotor(tmp_path):
    """20 g, T = 0.1 N m (the paper's Fig. 19-20 case): the run is captured at the 2nd critical, held by the
    hardening just above it; the branch's torque predicts that speed within 0.1 %, the linear one 1 % low."""
    case, result = paper_nonlinear("unbalance.0.mass=20e-3", "run.duration=12.0")
    summary_ = run_case(case, tmp_path / "run.h5")
    predicted = result.prediction
    linear = paper_nonlinear("unbalance.0.mass=20e-3", "run.duration=12.0", "model.order=2")[1].prediction
    print(f"measured: 20 g: run {summary_.outcome} at {summary_.verdict.final_speed:.3f} rad/s; order-4 prediction "
          f"{predicted.captured_speed:.3f}, linear {linear.captured_speed:.3f} rad/s")
    assert summary_.outcome == "captured" and summary_.verdict.captured_index == 2
    assert predicted.model == "order 4" and predicted == result.nonlinear.prediction
    assert predicted.outcome == "captured" and predicted.captured_index == 2
    assert predicted.captured_speed == pytest.approx(summary_.verdict.final_speed, rel=1e-3)
    assert linear.model == "linear" and linear.captured_speed < 0.995 * summary_.verdict.final_speed


@pytest.mark.slow
def test_at_order_4_response_predicts_with_the_order_4_model_by_default():
    """4.2 g, T = 0.1 N m, default keys: the linear pass torque of the 3rd critical (0.0990 N m) is below the
    drive and the order-4 one (0.1005 N m) above it, so only the order-4 model gives the run's answer
    (captured at the 3rd, test_slow_passage_at_order_4_is_weighed_on_the_hardening_branch).  Its branch is
    traced by default, and only its: the others' linear pass torques are more than 25 % from the drive."""
    result = compute_response(load_case(PAPER_CASE, ["unbalance.0.mass=4.2e-3"]))
    assert [r.index for r in result.nonlinear.resonances] == [3]
    assert result.resonances[2].pass_torque < 0.1 < result.nonlinear.resonances[0].pass_torque
    p = result.prediction
    assert (p.outcome, p.captured_index, p.model) == ("captured", 3, "order 4")
    assert summary(result)["prediction"]["model"] == "order 4"
    light = compute_response(load_case(PAPER_CASE))  # 3 g: every pass torque far from the drive
    assert light.nonlinear is None and light.prediction.model == "linear"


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
