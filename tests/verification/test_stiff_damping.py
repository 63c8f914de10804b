"""Stiff damping picks its integrator: heavy dampers make the reduced system stiff, and `auto` goes implicit.

A 0.6 m x r 5 mm aluminium shaft on bearings of 1e6 N/m and 8.5e3 N s/m, kept complete to 1e-4 (22 modes),
has overdamped modes at |lambda| = 2.5e6 1/s, 79 x its fastest oscillation: DOP853 needs 232,634 right-hand
sides for 0.05 s, Radau 113.
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from rotors import PAPER_CASE
from rotorsweep.rotor.case import case_from_dict, load_case
from rotorsweep.simulation.plan import STIFF_RATIO, plan_run, stiffness_ratio
from rotorsweep.simulation.runup import run_case


def stiff_shaft(**run) -> dict:
    bearings = [{"node": n, "kxx": 1e6, "kyy": 1e6, "cxx": 8.5e3, "cyy": 8.5e3} for n in (1, 9)]
    return {
        "material": {"density": 2700.0, "youngs_modulus": 70e9},
        "shaft": {"length": 0.6, "radius": 0.005, "elements": 8},
        "bearing": bearings,
        "unbalance": [{"node": 5, "mass": 1e-5, "eccentricity": 0.01}],
        "drive": {"kind": "torque", "torque": 1e-3},
        "run": {"completeness_tolerance": 1e-4, **run},
    }


def ratio(plan) -> float:
    speeds = (float(plan.nominal.min()), float(plan.nominal.max()))
    return stiffness_ratio(plan.model, plan.formulation.dynamics.basis, speeds)


def test_auto_integrates_a_stiff_reduced_system_with_radau_and_the_shipped_cases_explicitly():
    stiff = plan_run(case_from_dict(stiff_shaft(duration=0.05)))
    assert stiff.formulation.integrator == "Radau" and ratio(stiff) > 5 * STIFF_RATIO
    default = plan_run(case_from_dict(stiff_shaft(duration=0.05, completeness_tolerance=0.01)))
    assert default.formulation.integrator == "Radau"  # its 6 modes and the 4 attachment modes at the dampers
    for path in (PAPER_CASE, PAPER_CASE.parent / "fluid_film_bearings.toml"):
        for duration in ("run.duration=0.1", "run.duration=30"):  # a short run keeps modes far above its speeds
            plan = plan_run(load_case(path, [duration]))
            assert plan.formulation.integrator == "DOP853" and ratio(plan) < 0.2 * STIFF_RATIO


@pytest.mark.slow
def test_the_implicit_run_is_the_explicit_one(tmp_path):
    """5 ms of the stiff shaft both ways: every node's orbit and the spin speed agree to the tolerances."""
    files = {}
    for integrator in ("Radau", "DOP853"):
        case = case_from_dict(stiff_shaft(duration=0.005, output_rate=20000.0, rtol=1e-8, atol=1e-12,
                                          integrator=integrator))
        run_case(case, tmp_path / f"{integrator}.h5")
        with h5py.File(tmp_path / f"{integrator}.h5") as f:
            files[integrator] = {name: f[name][()] for name in ("response/u", "response/v", "spin/speed")}
    for name, value in files["Radau"].items():
        reference = files["DOP853"][name]
        np.testing.assert_allclose(value, reference, rtol=0, atol=1e-5 * np.abs(reference).max())
