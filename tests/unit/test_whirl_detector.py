"""The whirl detector (analysis/stability.py) on synthetic vibration with a known truth."""

from __future__ import annotations

import numpy as np
import pytest

from rotorsweep.analysis.stability import WhirlDetector, non_synchronous, whirl_frequency

RATE = 4000.0  # samples/s


def signal(duration: float, speed0: float, acceleration: float, whirl: float, growth, start: float = 1e-6,
           seed: int = 3):
    """A run-up's vibration at 2 nodes: a 1X orbit of slowly varying amplitude plus a whirl at ``whirl``
    rad/s (signed) whose growth rate is ``growth(t)`` (1/s), from amplitude ``start`` (m)."""
    t = np.arange(int(duration * RATE)) / RATE
    speed = speed0 + acceleration * t
    angle = speed0 * t + 0.5 * acceleration * t**2
    one_x = 2e-5 * (1 + 0.3 * t / duration) * np.exp(1j * (angle + 0.4))
    exponent = np.cumsum(growth(t)) / RATE
    free = start * np.exp(exponent + 1j * whirl * t)
    noise = 1e-12 * np.random.default_rng(seed).normal(size=(t.size, 2))
    z = np.stack([one_x + free, 0.5 * one_x + 0.3 * free], axis=1) + noise
    return t, angle, speed, z


def feed(detector, t, angle, speed, z, chunk=400):
    for i in range(0, t.size, chunk):
        s = slice(i, i + chunk)
        found = detector.update(t[s], angle[s], speed[s], z[s])
        if found is not None:
            return found
    return None


def test_non_synchronous_removes_a_slowly_varying_1x_orbit():
    """Over a detector window (20 revolutions) the 1X orbit goes and the whirl stays, within 10 %."""
    t = np.arange(1700) / RATE
    angle = 300.0 * t + 20.0 * t**2
    whirl = 1e-7 * np.exp(1j * 180.0 * t)
    z = (1e-4 * (1 + t + 0.5 * t**2) * np.exp(1j * angle) + whirl)[:, None]
    rest = non_synchronous(t, angle, z)[:, 0]
    assert np.sqrt(np.mean(np.abs(rest - whirl) ** 2)) < 0.1 * 1e-7
    assert whirl_frequency(t, rest) == pytest.approx(180.0, rel=1e-2)


@pytest.mark.parametrize("sense", [1, -1])
def test_a_growing_whirl_is_found_with_its_onset_frequency_and_sense(sense):
    """Growth rate ``0.8 (t - 1.5)`` 1/s: the onset is at t = 1.5 s (speed 450 rad/s) within 1 %."""
    t, angle, speed, z = signal(6.0, 300.0, 100.0, sense * 250.0, lambda t: 0.8 * (t - 1.5), start=1e-6)
    found = feed(WhirlDetector(np.array([200.0]), 0.15, 1e-9), t, angle, speed, z)
    assert found is not None
    assert found.onset_time == pytest.approx(1.5, abs=0.05)
    assert found.onset_speed == pytest.approx(450.0, rel=1e-2)
    assert found.frequency == pytest.approx(250.0, rel=1e-2)
    assert found.sense == sense
    assert found.time < 6.0 and found.growth_rate > 0


def test_a_decaying_whirl_and_noise_are_not_unstable():
    t, angle, speed, z = signal(6.0, 300.0, 100.0, 250.0, lambda t: -2.0 + 0 * t)
    assert feed(WhirlDetector(np.array([200.0]), 0.15, 1e-9), t, angle, speed, z) is None


def test_growth_inside_a_critical_band_is_not_judged():
    """A whirl that grows only while the speed is in a critical's band (a passage) is no instability."""
    t, angle, speed, z = signal(4.0, 300.0, 100.0, 250.0, lambda t: np.where(t < 2.0, 3.0, -3.0))
    assert feed(WhirlDetector(np.array([400.0]), 0.3, 1e-9), t, angle, speed, z) is None
    found = feed(WhirlDetector(np.array([2000.0]), 0.3, 1e-9), t, angle, speed, z)  # same signal, no band there
    assert found is not None


def test_growth_below_the_floor_is_not_unstable():
    t, angle, speed, z = signal(3.0, 300.0, 100.0, 250.0, lambda t: 3.0 + 0 * t, start=1e-12)
    assert feed(WhirlDetector(np.array([100.0]), 0.15, 1e-6), t, angle, speed, z) is None
