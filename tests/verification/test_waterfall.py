"""Waterfall spectra against known synthetic orders."""

import numpy as np
import pytest

from rotors import A1, A2, AN, NATURAL, RATE, peak, ramp, whirl
from rotorsweep.simulation.waterfall import (
    amplitude_spectrum,
    band_windows,
    waterfall,
)


def test_whirl_waterfall_shows_each_order_at_its_frequency_and_amplitude():
    t, speed, angle = ramp()
    result = waterfall(t, speed, whirl(t, angle), bands=40)
    assert result.speed.size == 40 and result.amplitude.shape == (40, result.frequency.size)
    np.testing.assert_allclose(result.speed, 205.0 + 10.0 * np.arange(40), rtol=1e-4)
    assert result.frequency.min() < -2 * speed.max() and np.all(np.diff(result.frequency) > 0)
    for band, centre in enumerate(result.speed):
        for target, amplitude in ((centre, A1), (-2 * centre, A2), (NATURAL, AN)):
            offset, found = peak(result, band, target)
            assert abs(offset) <= 1.0, (centre, target, offset)
            assert found == pytest.approx(amplitude, rel=0.03), (centre, target)
        # backward 1X and forward 2X are absent: the whirl directions are separated
        assert peak(result, band, -centre)[1] < 0.01 * A1
        assert peak(result, band, 2 * centre)[1] < 0.01 * A1


def test_real_dof_waterfall_is_one_sided_with_amplitude_correct_orders():
    t, speed, angle = ramp()
    u = A1 * np.cos(angle) + A2 * np.cos(2 * angle)
    result = waterfall(t, speed, u, bands=20)
    assert result.frequency[0] == 0.0 and np.all(result.frequency >= 0)
    for band, centre in enumerate(result.speed):
        assert peak(result, band, centre)[1] == pytest.approx(A1, rel=0.03)
        assert peak(result, band, 2 * centre)[1] == pytest.approx(A2, rel=0.03)


def test_spectrum_of_on_bin_sinusoids_and_constants_is_exact():
    n = 256
    k = np.arange(n)
    two_sided = amplitude_spectrum(2.5 * np.exp(2j * np.pi * 32 * k / 256), 1024)
    assert two_sided[512 + 128] == pytest.approx(2.5, rel=1e-12)  # fftshift: bin 128 of 1024 at index 640
    one_sided = amplitude_spectrum(0.7 + 1.5 * np.cos(2 * np.pi * 32 * k / 256), 1024)
    assert one_sided[0] == pytest.approx(0.7, rel=1e-3)
    assert one_sided[128] == pytest.approx(1.5, rel=1e-3)


def test_windows_cover_their_band_and_enough_revolutions():
    t, speed, _ = ramp(duration=2.0, start=0.0, acceleration=200.0)
    edges = np.linspace(0.0, speed.max(), 21)
    centres, starts, stops = band_windows(t, speed, edges, revolutions=5.0)
    np.testing.assert_allclose(centres, 0.5 * (edges[:-1] + edges[1:]))
    covered = t[stops - 1] - t[starts]
    assert np.all(covered >= np.minimum(5 * 2 * np.pi / centres, t[-1]) - 2 / RATE)
    for lo, hi, a, b in zip(edges[:-1], edges[1:], starts, stops):
        assert speed[a] <= lo + 200.0 / RATE and speed[b - 1] >= hi - 200.0 / RATE


def test_a_constant_speed_record_is_one_band():
    t = np.arange(0.0, 1.0, 1 / RATE)
    result = waterfall(t, np.full(t.size, 300.0), A1 * np.exp(300j * t), bands=10)
    assert result.speed.tolist() == [300.0]
    assert peak(result, 0, 300.0)[1] == pytest.approx(A1, rel=0.01)
