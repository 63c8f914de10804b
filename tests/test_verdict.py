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
