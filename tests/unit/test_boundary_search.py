"""Stability boundary: bisection against oracles with known thresholds, passing rules, fits."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rotorsweep.errors import CaseError
from rotorsweep.studies.boundary import (
    ROUNDING_SLACK,
    Search,
    bisection_steps,
    coefficient_units,
    find_threshold,
    parse_search,
    polynomial_fit,
)
from rotorsweep.studies.study import PassageFigures, Row

# --- bisection on stub oracles -----------------------------------------------------------------


class Oracle:
    """Passes at and above ``threshold``; counts its calls."""

    def __init__(self, threshold: float) -> None:
        self.threshold, self.calls = threshold, 0

    def __call__(self, value: float) -> bool:
        self.calls += 1
        return value >= self.threshold


@given(
    low=st.floats(-1e3, 1e3),
    width=st.floats(1e-3, 1e3),
    fraction=st.floats(0.0, 1.0, exclude_min=True),
    divisions=st.integers(1, 2000),
)
def test_bisection_brackets_a_known_threshold_within_tolerance(low, width, fraction, divisions):
    high = low + width
    threshold = min(low + fraction * width, high)
    tolerance = width / divisions
    oracle = Oracle(threshold)
    search = find_threshold(oracle, low, high, tolerance)
    if not low < threshold:  # rounding put the threshold on the low end: that end passes
        assert search.status.startswith("invalid bracket: the low end")
        return
    assert search.status == "ok"
    bracket_low, bracket_high = search.bracket
    assert bracket_low < threshold <= bracket_high
    assert bracket_high - bracket_low <= tolerance * (1 + ROUNDING_SLACK)
    assert search.threshold == bracket_high
    assert 0 <= search.threshold - threshold <= tolerance * (1 + ROUNDING_SLACK)
    steps = bisection_steps(width, tolerance)  # exact arithmetic; a rounded width may need one more
    assert steps <= oracle.calls - 2 <= steps + 1


@pytest.mark.parametrize("low, high, tolerance", [(0.02, 0.5, 0.0075), (0.0, 0.32, 0.005), (0.1, 0.9, 0.0125)])
def test_bisection_takes_exactly_the_planned_steps_when_the_ratio_is_a_power_of_two(low, high, tolerance):
    """(high - low) / tolerance = 64: six halvings, although the halved widths round above the tolerance."""
    oracle = Oracle(low + 0.37 * (high - low))
    find_threshold(oracle, low, high, tolerance)
    assert oracle.calls - 2 == bisection_steps(high - low, tolerance) == 6


def test_bisection_step_count():
    assert bisection_steps(1.0, 1.0) == 0
    assert bisection_steps(1.0, 0.5) == 1
    assert bisection_steps(1.0, 0.3) == 2  # 1 -> 0.5 -> 0.25
    assert bisection_steps(1.0, 0.25) == 2


@pytest.mark.parametrize(
    ("threshold", "status"),
    [
        (-1.0, "invalid bracket: the low end 0.0 already passes"),
        (11.0, "invalid bracket: the high end 10.0 does not pass"),
    ],
)
def test_a_bracket_that_does_not_straddle_the_threshold_is_reported(threshold, status):
    oracle = Oracle(threshold)
    search = find_threshold(oracle, 0.0, 10.0, 0.1)
    assert search.status == status
    assert oracle.calls == 2
    assert math.isnan(search.threshold) and all(math.isnan(v) for v in search.bracket)


def test_bracket_ends_may_be_judged_in_either_order():
    search = Search(0.0, 8.0, 1.0)
    assert search.trials() == (0.0, 8.0)
    search = search.record(8.0, True)
    assert search.trials() == (0.0,)
    assert search.remaining() == 1 + 3
    search = search.record(0.0, False)
    assert search.trials() == (4.0,)


def test_a_failed_run_stops_the_search():
    search = Search(0.0, 8.0, 1.0).record(0.0, False).fail("solver failed")
    assert search.trials() == () and search.remaining() == 0
    assert search.record(8.0, True) == search
    assert search.status == "failed: solver failed"
    assert math.isnan(search.threshold)


# --- xarray ------------------------------------------------------------------------------------


def judged(*passages: tuple[int, int, bool]) -> Row:
    """A completed run's row that judged ``(critical, direction, passed)`` passages."""
    figures = {(k, d): PassageFigures(100.0 * k, passed, 1e-4, 10.0) for k, d, passed in passages}
    return Row("stopped", passages=figures)


def test_passing_means_the_numbered_critical_was_passed():
    row = judged((2, 1, True), (3, 1, False))  # a run starting above the 1st critical
    assert row.passed_at(2)
    assert not row.passed_at(3)
    assert not row.passed_at(1)  # not within reach
    assert not row.passed_at(4)
    tripped = judged((1, 1, True), (2, 1, False), (2, -1, True), (1, -1, True))
    assert tripped.passed_at(1) and not tripped.passed_at(2)  # going up decides


# --- fits and parsing --------------------------------------------------------------------------


def test_fits_recover_known_polynomials_and_skip_missing_thresholds():
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    cubic = np.array([0.5, -2.0, 1.0, 3.0])
    y = np.polyval(cubic, x)
    y[2] = np.nan  # a search that did not succeed
    np.testing.assert_allclose(polynomial_fit(x, y, 3), cubic, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(polynomial_fit(x, 2.0 * x + 1.0, 1), [2.0, 1.0], rtol=1e-12)
    assert np.isnan(polynomial_fit(x[:3], y[:3], 3)).all()  # a cubic needs 4 points


def test_coefficient_units_follow_the_powers():
    assert coefficient_units("rad/s^2", "kg", 3) == "rad/s^2 per kg^3, rad/s^2 per kg^2, rad/s^2 per kg, rad/s^2"
    assert coefficient_units("N m", "1", 1) == "N m, N m"


@pytest.mark.parametrize("text", ["drive.torque", "drive.torque=1", "drive.torque=2:1", "=1:2", "drive.torque=a:2",
                                  "drive.torque=1:inf"])
def test_malformed_search_is_rejected(text):
    with pytest.raises(CaseError, match="expected KEY=LO:HI"):
        parse_search(text)
