"""Bearing coefficient tables: their keys, the interpolation law and the kernel's parameters."""

from __future__ import annotations

import re

import numpy as np
import pytest

from rotors import tiny_rotor
from rotorsweep.errors import CaseError
from rotorsweep.rotor.case import case_from_dict
from rotorsweep.rotor.model import build_model

# --- the case ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("bearing", "message"),
    [
        ({"kxx": [1.0, 2.0]}, "bearing.0: kxx is an array: give speeds (rad/s), one spin speed per value"),
        ({"kxx": [1.0, 2.0], "speeds": [0.0]}, "bearing.0: speeds has 1 point(s): a coefficient table needs at least 2"),
        ({"kxx": [1.0, 2.0], "speeds": [5.0, 5.0]}, "bearing.0: speeds must be strictly increasing (rad/s)"),
        ({"kxx": [1.0, 2.0, 3.0], "speeds": [0.0, 1.0]}, "bearing.0: kxx has 3 values for 2 speeds: give one each"),
        ({"speeds": [0.0, 1.0]}, "bearing.0: speeds is given but no coefficient is an array"),
        ({"kyy": [1.0, -2.0], "speeds": [0.0, 1.0]},
         "bearing.0.kyy.1 = -2.0 is not allowed: expected a finite number >= 0 (N/m)"),
        ({"cxx": [1.0, -2.0], "speeds": [0.0, 1.0]},
         "bearing.0.cxx.1 = -2.0 is not allowed: expected a finite number >= 0 (N s/m)"),
        ({"cxx": -2.0}, "bearing.0.cxx = -2.0 is not allowed: expected a finite number >= 0 (N s/m)"),
        ({"kxy": [1.0, "x"], "speeds": [0.0, 1.0]}, 'bearing.0.kxy.1 = "x" is not allowed: expected a finite number (N/m)'),
    ],
)
def test_bad_tables_name_the_key(bearing, message):
    case = tiny_rotor()
    case["bearing"][0] |= bearing
    with pytest.raises(CaseError, match=re.escape(message)):
        case_from_dict(case)


def test_coefficients_are_linear_between_table_speeds_and_held_outside():
    case = tiny_rotor()
    case["bearing"][0] |= {"speeds": [100.0, 300.0], "kxx": [1e5, 3e5]}
    case["bearing"][1] |= {"speeds": [0.0, 200.0], "cyy": [20.0, 40.0]}
    bearings = build_model(case_from_dict(case)).bearings
    assert bearings.speeds.tolist() == [0.0, 100.0, 200.0, 300.0]  # the union of both tables
    k, c = bearings.at(np.array([0.0, 50.0, 150.0, 250.0, 1e4]))
    np.testing.assert_allclose(k[:, 0, 0, 0], [1e5, 1e5, 1.5e5, 2.5e5, 3e5], rtol=1e-14)
    np.testing.assert_allclose(c[:, 1, 1, 1], [20.0, 25.0, 35.0, 40.0, 40.0], rtol=1e-14)
    np.testing.assert_array_equal(k[:, 1, 1, 1], 1e5)


def test_tabulated_kernel_parameters_are_the_named_operators_then_the_tables():
    import inspect

    from rotorsweep.analysis.kernels import (
        BearingTables,
        KernelOperators,
        equations_of_motion_tabulated,
    )

    parameters = list(inspect.signature(equations_of_motion_tabulated.py_func).parameters)
    assert parameters[:4] == ["y", "drive_torque", "prescribed_acceleration", "load"]
    assert tuple(parameters[4:]) == KernelOperators._fields + BearingTables._fields
