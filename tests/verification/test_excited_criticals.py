"""Every resonance the unbalance excites is a critical speed: anisotropic supports, backward and planar crossings.

The anisotropic Jeffcott rotor (``kyy = 2.5 kxx`` at both bearings) decouples: ``M x'' + c x' + k_x x = m e W^2
cos(psi)`` and the same in y with ``k_y`` and ``sin(psi)``, so ``X = m e W^2 / (k_x - M W^2 + i c W)``,
``Y = -i m e W^2 / (k_y - M W^2 + i c W)`` and ``T_res = c W (|X|^2 + |Y|^2) / 2``.  Both of its 1X crossings
are planar modes: before the critical speeds were chosen by excitation, neither was judged.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from rotors import PAPER_CASE, SOMMERFELD, Jeffcott, paper
from rotorsweep.analysis import modal
from rotorsweep.analysis.criticals import judged_criticals
from rotorsweep.analysis.harmonic import orbit_axes
from rotorsweep.analysis.response import steady_whirl
from rotorsweep.rotor.case import case_from_dict, load_case
from rotorsweep.rotor.model import build_model
from rotorsweep.simulation.response_io import compute_response

RATIO = 2.5  # kyy / kxx


class Anisotropic(Jeffcott):
    """The Sommerfeld Jeffcott rotor on bearings ``RATIO`` times stiffer in y than in x."""

    def case(self, drive: dict, run: dict | None = None, order: int = 2, **extra) -> dict:
        case = super().case(drive, run, order, **extra)
        for bearing in case["bearing"]:
            bearing["kyy"] = RATIO * bearing["kxx"]
        return case

    def amplitudes(self, speed):
        """The closed-form complex amplitudes (X, Y) (m) of the decoupled planes at ``speed`` (rad/s)."""
        w = np.asarray(speed, dtype=float)
        force = self.unbalance_mass * self.eccentricity * w**2
        x = force / (self.stiffness - self.mass * w**2 + 1j * self.damping * w)
        y = -1j * force / (RATIO * self.stiffness - self.mass * w**2 + 1j * self.damping * w)
        return x, y

    def resistive_torque(self, speed):
        x, y = self.amplitudes(speed)
        return 0.5 * self.damping * np.asarray(speed) * (np.abs(x) ** 2 + np.abs(y) ** 2)

    def major_axis(self, speed):
        return orbit_axes(*self.amplitudes(speed))[0]

    def natural(self, plane: int) -> float:
        return float(np.sqrt((1.0, RATIO)[plane] * self.stiffness / self.mass))


ROTOR = Anisotropic(**SOMMERFELD)


def closed_form_peak(f, plane: int) -> tuple[float, float]:
    """Maximiser and maximum of ``f`` near the natural frequency of ``plane`` (0 x, 1 y)."""
    w = ROTOR.natural(plane)
    best = minimize_scalar(lambda s: -f(s), bounds=(0.8 * w, 1.3 * w), method="bounded", options={"xatol": 1e-10})
    return float(best.x), float(f(best.x))


def test_isotropic_backward_modes_are_not_excited_and_the_paper_keeps_its_criticals():
    """A forward force cannot excite a backward mode of an isotropic rotor: its forward content is rounding."""
    model = build_model(load_case(PAPER_CASE))
    found = modal.critical_speeds(model, 1500.0)
    assert np.all(found.forward_content[found.whirl < 0] < 1e-10)
    assert np.all(found.forward_content[found.whirl > 0] > 1 - 1e-10)
    judged = judged_criticals(model, found)
    np.testing.assert_array_equal(judged.speed, found.forward)
    np.testing.assert_allclose(judged.speed, [166.18, 304.10, 1054.33], atol=0.005)
    assert judged.whirl_names == ["forward"] * 3


def test_anisotropic_jeffcott_response_matches_the_decoupled_closed_form():
    """Two planar criticals at the closed-form peaks of the orbit; T_res, its peaks and the pass torques."""
    case = ROTOR.case({"kind": "torque", "torque": 1e-3}, {"duration": 6.0},
                      response={"max_speed": 3.0 * ROTOR.natural(1), "points": 300})
    result = compute_response(case_from_dict(case))
    first, second = result.resonances[:2]
    assert (first.whirl, second.whirl) == (0, 0)
    for resonance, plane in ((first, 0), (second, 1)):
        peak_speed, _ = closed_form_peak(ROTOR.major_axis, plane)
        assert resonance.speed == pytest.approx(peak_speed, rel=1e-5)
        _, torque_peak = closed_form_peak(ROTOR.resistive_torque, plane)
        assert resonance.resistive_torque_peak == pytest.approx(torque_peak, rel=1e-4)
        assert resonance.pass_torque == pytest.approx(torque_peak, rel=1e-4)
    speeds = result.whirl.speed
    np.testing.assert_allclose(result.whirl.resistive_torque, ROTOR.resistive_torque(speeds), rtol=1e-4)


LOWER, UPPER = (closed_form_peak(ROTOR.resistive_torque, plane)[1] for plane in (0, 1))


@pytest.mark.parametrize(("torque", "outcome", "captured"), [
    (0.5 * LOWER, "captured", 1),  # below the lower peak: held at the lower critical
    (np.sqrt(LOWER * UPPER), "captured", 2),  # between the peaks (2 x above one, 2 x below the other): the upper
    (2.0 * UPPER, "passed", None),  # above both
])
def test_anisotropic_jeffcott_run_up_is_judged_at_both_planar_criticals(simulate, torque, outcome, captured):
    """A torque drive from 20 rad/s: captured at the speed where T_res(W) = T on the critical's rising flank."""
    assert UPPER > 3.5 * LOWER  # the y plane's peak is 4 x the x plane's: the middle torque is 2 x from both
    case = ROTOR.case({"kind": "torque", "torque": torque, "initial_speed": 20.0},
                      {"duration": 14.0 if captured else 3.0, "rtol": 1e-8}, verdict={"capture_revolutions": 5.0})
    res = simulate(case)
    verdict = res.summary.verdict
    assert res.summary.outcome == outcome
    assert verdict.index[0] == 1 and verdict.whirl.tolist() == [0] * verdict.index.size
    assert bool(verdict.passed[0]) == (captured != 1)
    if captured != 1:
        assert verdict.index.tolist() == [1, 2] and bool(verdict.passed[1]) == (captured is None)
    if captured is not None:
        plane = captured - 1
        flank = brentq(lambda w: float(ROTOR.resistive_torque(w)) - torque, 0.7 * ROTOR.natural(plane),
                       closed_form_peak(ROTOR.resistive_torque, plane)[0])
        assert verdict.captured_index == captured
        held = res.speed[res.t > res.t[-1] - 2.0]  # a planar whirl's torque beats at 2X: +-0.2 % on the speed
        assert np.mean(held) == pytest.approx(flank, rel=1e-3)
        assert verdict.final_speed == pytest.approx(flank, rel=5e-3)
        assert verdict.as_json()["criticals"][plane]["whirl"] == "planar"


def test_heavily_damped_criticals_are_the_peaks_of_the_response():
    """The shipped fluid-film case: each judged critical is a local maximum of the largest orbit over the nodes
    of the full model's linear response (a fine grid, independent of the search), not the 1X crossing."""
    model = build_model(load_case(PAPER_CASE.parent / "fluid_film_bearings.toml"))
    judged = judged_criticals(model, modal.critical_speeds(model, 1500.0))
    assert judged.speed.size >= 3
    grid = np.linspace(100.0, 1500.0, 7001)
    largest = steady_whirl(model, grid).major.max(axis=1)
    interior = np.flatnonzero((largest[1:-1] > largest[:-2]) & (largest[1:-1] >= largest[2:])) + 1
    np.testing.assert_allclose(judged.speed[:3], grid[interior][:3], atol=2 * (grid[1] - grid[0]))
    assert np.all(np.abs(judged.speed[:3] / judged.crossing[:3] - 1) > 0)
    assert judged.speed[1] > 1.25 * judged.crossing[1]  # damping moved this peak far from its crossing


@pytest.mark.slow
def test_a_run_up_held_at_a_backward_critical_is_captured_there(tmp_path):
    """The paper rotor with ``kyy = 4 kxx``: its lowest crossing is labelled backward, and a weak drive is held
    there; it used to be reported ``passed``, with the critical left out of the table."""
    from rotorsweep.simulation.runup import run_case

    case = paper("bearing.0.kyy=4e5", "bearing.1.kyy=4e5", "unbalance.0.mass=0.012", "drive.torque=0.004",
                 "drive.initial_speed=150", "run.duration=12", "model.order=2")
    summary = run_case(case, tmp_path / "held.h5")
    verdict = summary.verdict
    assert summary.outcome == "captured" and verdict.captured_index == 1
    assert verdict.whirl[0] == -1 and verdict.as_json()["criticals"][0]["whirl"] == "backward"
    assert verdict.final_speed == pytest.approx(verdict.criticals[0], rel=0.02)
