"""The paper case (Table 2): it passes the first two critical speeds in 8 s, at the modes' criticals."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from rotors import PAPER_CASE as PAPER
from rotorsweep.rotor.case import load_case
from rotorsweep.rotor.model import build_model
from rotorsweep.simulation.runup import run_case

# --- 10. the paper case on a short run -----------------------------------------------------------


def test_paper_case_passes_the_first_two_critical_speeds_in_8_s(tmp_path):
    """cases/paper_table2.toml, run.duration = 8: 166 and 304 rad/s passed, each peak above its critical
    and below the next; the passages at the rigid rotor's times (T/J t) within 1 %."""
    from rotorsweep.analysis.modal import critical_speeds

    case = load_case(PAPER, ["run.duration=8"])
    summary = run_case(case, tmp_path / "paper.h5")
    verdict = summary.verdict
    forward = critical_speeds(build_model(case), 1500.0).forward  # includes the 3rd, ~1054 rad/s
    print(f"measured: paper 8 s: criticals {verdict.criticals}, peaks {verdict.peak_amplitude} m at "
          f"{verdict.peak_speed} rad/s, passages {verdict.passage_time} s, final {verdict.final_speed:.2f} rad/s")
    assert summary.outcome == "passed"
    np.testing.assert_allclose(verdict.criticals, [166.2, 304.1], rtol=2e-3)
    assert np.all(verdict.passed)
    following = forward[forward > verdict.criticals[-1] * 1.01][0]  # the next critical, not the same one
    upper = np.append(verdict.criticals[1:], following)
    assert np.all(verdict.peak_speed > verdict.criticals) and np.all(verdict.peak_speed < upper)
    acceleration = case.drive.torque / build_model(case).polar_inertia
    np.testing.assert_allclose(verdict.passage_time, verdict.criticals / acceleration, rtol=1e-2)
    assert verdict.final_speed == pytest.approx(8 * acceleration, rel=1e-2)


def test_run_critical_speeds_equal_the_modes_command(tmp_path):
    """The run file's critical speeds (found on a modal basis) agree with `rotorsweep modes` (full model)."""
    from rotorsweep.analysis.modal import critical_speeds

    case = load_case(PAPER, ["run.duration=25", "run.output_rate=100"])
    run_case(case, tmp_path / "run.h5")
    with h5py.File(tmp_path / "run.h5", "r") as f:
        forward, backward = f["critical_speeds/forward"][()], f["critical_speeds/backward"][()]
    full = critical_speeds(build_model(case), float(forward[-1]) * 1.01)
    np.testing.assert_allclose(forward, full.forward, rtol=1e-5)
    np.testing.assert_allclose(backward, full.backward[: backward.size], rtol=1e-5)
