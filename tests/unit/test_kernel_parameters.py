"""The compiled kernel takes the named operators."""

from __future__ import annotations


def test_kernel_parameters_are_the_named_operators():
    """``equations_of_motion`` takes ``KernelOperators`` unpacked: its parameters after ``load`` carry the field names."""
    import inspect

    from rotorsweep.analysis.kernels import KernelOperators, equations_of_motion

    parameters = list(inspect.signature(equations_of_motion.py_func).parameters)
    assert parameters[:4] == ["y", "drive_torque", "prescribed_acceleration", "load"]
    assert tuple(parameters[4:]) == KernelOperators._fields
