"""Fixtures shared by tests/unit, tests/verification and tests/cli; the plain builders are in tests/rotors.py."""

from __future__ import annotations

import sys

import pytest

from rotors import Jeffcott, RunResult, flexible_rotor, harmonic_fit, read_result
from rotorsweep.rotor.case import case_from_dict
from rotorsweep.simulation.runup import run_case


@pytest.fixture
def jeffcott():
    """The :class:`Jeffcott` rotor factory: ``jeffcott(zeta=..., unbalance_mass=...)``."""
    return Jeffcott


@pytest.fixture
def flexible():
    """The :func:`flexible_rotor` case builder."""
    return flexible_rotor


@pytest.fixture
def simulate(tmp_path):
    """``simulate(case_dict, name="run.h5") -> RunResult``: validate, ``run_case`` and read the file."""

    def _simulate(case: dict, name: str = "run.h5") -> RunResult:
        return read_result(run_case(case_from_dict(case), tmp_path / name))

    return _simulate


@pytest.fixture
def fit_harmonic():
    return harmonic_fit


@pytest.fixture(autouse=True)
def close_figures():
    yield
    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")
