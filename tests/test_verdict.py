"""Verdict bookkeeping on hand-made speed histories (no integration): peaks, passages, capture."""

import numpy as np

from rotorsweep.verdict import Passage, PassageTracker, judge, passages_within_reach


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


def test_a_spin_held_in_a_band_is_captured_there():
    """Speed rises to 20.5 rad/s and stays: captured at critical 2 (above it, as hardening allows)."""
    tracker = PassageTracker(np.array([10.0, 20.0, 30.0]), [Passage(k, 1, 0.0, np.inf) for k in range(3)], band=0.15)
    t = np.linspace(0.0, 10.0, 1001)
    speed = np.minimum(10.0 * t, 20.5)
    tracker.update(t, speed, np.full((t.size, 1), 1e-4), np.ones((t.size, 2)))
    verdict = judge(tracker, t, speed, nominal_acceleration=10.0, capture_fraction=0.1, capture_revolutions=5.0)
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
