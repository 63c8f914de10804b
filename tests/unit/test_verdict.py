"""Verdict bookkeeping on hand-made speed histories (no integration): peaks, passages, capture."""

import numpy as np
import pytest

from rotorsweep.analysis.verdict import Passage, PassageTracker, judge, passages_within_reach, steady_balance


def test_a_critical_in_reach_but_never_reached_has_no_peak():
    """Speeds 0 -> 14 rad/s (below the split at sqrt(10 x 20) = 14.14) with criticals 10, 20, 30:
    critical 1 passed with its peak; 2 and 3 get NaN, not 0."""
    tracker = PassageTracker(np.array([10.0, 20.0, 30.0]), [Passage(k, 1, 0.0, np.inf) for k in range(3)], band=0.15)
    t = np.linspace(0.0, 1.4, 141)
    speed = 10.0 * t
    radial = np.exp(-((speed - 10.5) ** 2))[:, None] * np.array([1e-4, 2e-4])  # node 2 is the larger
    tracker.update(t, speed, radial, np.ones((t.size, 2)))
    verdict = judge(tracker, t, speed, nominal_acceleration=10.0, capture_fraction=0.1, capture_revolutions=1.0)
    assert verdict.outcome == "incomplete"
    assert list(verdict.passed) == [True, False, False]
    np.testing.assert_allclose(verdict.passage_time[0], 1.0, rtol=1e-12)
    assert verdict.peak_amplitude[0] == np.max(radial) and verdict.peak_node[0] == 2
    assert np.all(np.isnan(verdict.peak_amplitude[1:])) and np.all(verdict.peak_node[1:] == 0)
    criticals = verdict.as_json()["criticals"]
    assert [c["peak_amplitude"] for c in criticals[1:]] == [None, None]


def held_at_20_5(revolutions: float):
    """The verdict of a speed rising at 10 rad/s^2 to 20.5 rad/s and staying there, criticals 10, 20, 30 rad/s."""
    tracker = PassageTracker(np.array([10.0, 20.0, 30.0]), [Passage(k, 1, 0.0, np.inf) for k in range(3)], band=0.15)
    t = np.linspace(0.0, 10.0, 1001)
    speed = np.minimum(10.0 * t, 20.5)
    tracker.update(t, speed, np.full((t.size, 1), 1e-4), np.ones((t.size, 2)))
    return judge(tracker, t, speed, nominal_acceleration=10.0, capture_fraction=0.1, capture_revolutions=revolutions)


def test_a_spin_held_in_a_band_is_captured_there():
    """Speed rises to 20.5 rad/s and stays: captured at critical 2 (above it, as hardening allows)."""
    verdict = held_at_20_5(5.0)
    assert verdict.outcome == "captured"
    assert verdict.captured_index == 2 and verdict.captured_speed == 20.5
    assert list(verdict.passed) == [True, False, False]


def test_a_trip_makes_passages_going_up_and_then_down():
    """Nominal speed up to 25 rad/s until the trip at 1 s, then down to 0: criticals 10 and 20 are met
    going up (in that order) and going down (20, then 10); 30 is never reached."""
    t = np.linspace(0.0, 2.0, 201)
    nominal = np.where(t <= 1.0, 25.0 * t, 25.0 * (2.0 - t))
    passages = passages_within_reach(np.array([10.0, 20.0, 30.0]), t, nominal, (1.0,))
    assert [(p.critical, p.direction, p.start, p.stop) for p in passages] == [
        (0, 1, 0.0, 1.0), (1, 1, 0.0, 1.0), (1, -1, 1.0, np.inf), (0, -1, 1.0, np.inf)]
    tracker = PassageTracker(np.array([10.0, 20.0, 30.0]), passages, band=0.15)
    tracker.update(t, nominal, np.full((t.size, 1), 1e-4), np.ones((t.size, 2)))
    np.testing.assert_allclose(tracker.passage_time, [0.4, 0.8, 1.2, 1.6], rtol=1e-12)
    assert tracker.passed().all()


def test_quasi_static_passage_time_of_a_bottleneck_grows_like_the_margin_to_the_minus_half():
    """Net torque ``delta + a (W - W0)^2`` (N m) over a wide band: ``J int dW / net -> pi J / sqrt(a delta)``.

    The closed form of the bottleneck integral; halving the margin 6 times multiplies the time by
    ``2^(1/2)`` each time, to the closed form's accuracy (the band is cut at +-10 rad/s).
    """
    inertia, a, w0 = 0.002, 1e-3, 100.0
    speeds = np.linspace(w0 - 10.0, w0 + 10.0, 400001)
    times = []
    for delta in 1e-4 / 2.0 ** np.arange(6):
        balance = steady_balance(1, speeds, delta + a * (speeds - w0) ** 2, inertia, "linear")
        assert balance.margin == pytest.approx(delta, rel=1e-9)
        closed = 2 * inertia / np.sqrt(a * delta) * np.arctan(10.0 * np.sqrt(a / delta))
        assert balance.time_to_pass == pytest.approx(closed, rel=1e-6)
        times.append(balance.time_to_pass)
    np.testing.assert_allclose(np.diff(np.log(times)) / np.log(2.0), 0.5, atol=0.02)
    held = steady_balance(1, speeds, -1e-4 + a * (speeds - w0) ** 2, inertia, "linear")
    assert held.margin < 0 and held.time_to_pass == np.inf


def test_a_captured_verdict_with_no_equilibrium_ahead_is_a_slow_passage():
    captured = held_at_20_5(2.0)
    assert captured.outcome == "captured"
    ahead = steady_balance(2, np.linspace(20.5, 23.0, 11), np.full(11, 1e-3), 0.002, "linear")
    slow = captured.weighed(ahead)
    assert slow.outcome == "slow" and slow.captured_index is None and slow.balance is ahead
    assert slow.as_json()["steady_balance"]["time_to_pass"] == pytest.approx(0.002 * 2.5 / 1e-3)
    held = captured.weighed(steady_balance(2, np.linspace(20.5, 23.0, 11), np.linspace(-1e-3, 1e-3, 11), 0.002, "linear"))
    assert held.outcome == "captured" and held.captured_index == 2 and held.as_json()["steady_balance"]["time_to_pass"] is None
