"""Shared small rotors for the run-up tests (tests/test_dynamics.py, tests/test_runup.py).

Every builder returns a raw case *dictionary* (as parsed from TOML), so a test can change any
key before validating it with ``case_from_dict``.  The rotors are chosen to be cheap to
integrate (few elements, low critical speeds) and to have a closed-form or one-DOF truth;
docs/verification.md explains each choice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np
import pytest

from rotorsweep.case import case_from_dict
from rotorsweep.runup import RunSummary, run_case

ALUMINIUM = {"density": 2700.0, "youngs_modulus": 70e9}  # the paper's Table 2 material
PAPER_CASE = Path(__file__).resolve().parents[1] / "cases" / "paper_table2.toml"


def flexible_rotor(
    *,
    elements: int = 4,
    damping: float = 20.0,
    kyy: float = 1e5,
    kxy: float = 0.0,
    disk: bool = True,
    unbalance_z: float = 0.3,
    unbalance_mass: float = 3e-3,
    eccentricity: float = 0.025,
    angle: float = 0.0,
    drive: dict | None = None,
    order: int = 2,
    run: dict | None = None,
) -> dict:
    """The paper's aluminium shaft (1.2 m, r = 25 mm) on two bearings kxx = 1e5 N/m, few elements.

    With ``disk`` a 2 kg disk (J_p = 0.02, J_t = 0.01 kg m^2) sits at z = 0.9 m, so gyroscopic
    coupling and a lumped inertia point are exercised; the unbalance sits at ``unbalance_z``.
    ``kxy`` adds cross-coupled (circulatory) bearing stiffness at both bearings (``kyx = -kxy``).
    """
    bearings = [
        {"z": z, "kxx": 1e5, "kyy": kyy, "kxy": kxy, "kyx": -kxy, "cxx": damping, "cyy": damping}
        for z in (0.0, 1.2)
    ]
    case = {
        "material": dict(ALUMINIUM),
        "shaft": {"length": 1.2, "radius": 0.025, "elements": elements},
        "bearing": bearings,
        "unbalance": [{"z": unbalance_z, "mass": unbalance_mass, "eccentricity": eccentricity, "angle": angle}],
        "drive": drive or {"kind": "speed", "initial_speed": 150.0},
        "model": {"order": order},
        "run": {"duration": 0.3, "output_rate": 500.0, **(run or {})},
    }
    if disk:
        case["disk"] = [{"z": 0.9, "mass": 2.0, "polar_inertia": 0.02, "diametral_inertia": 0.01}]
    return case


def tiny_rotor(**run) -> dict:
    """The paper's aluminium shaft on 4 elements, torque-driven through its first critical (166 rad/s)."""
    bearings = [{"node": n, "kxx": 1e5, "kyy": 1e5, "cxx": 20.0, "cyy": 20.0} for n in (1, 5)]
    return {
        "material": dict(ALUMINIUM),
        "shaft": {"length": 1.2, "radius": 0.025, "elements": 4},
        "bearing": bearings,
        "unbalance": [{"node": 2, "mass": 3e-3, "eccentricity": 0.025}],
        "drive": {"kind": "torque", "acceleration": 1500.0},
        "run": {"duration": 0.2, "output_rate": 200.0, **run},
    }


@dataclass(frozen=True)
class Jeffcott:
    """A Jeffcott-like rotor: a heavy central disk on a stiff, light shaft between two soft bearings.

    The shaft (0.4 m, r = 20 mm, E = 2e14 Pa, rho = 100 kg/m^3) is 2e6 times stiffer than the
    bearings and weighs 0.5 % of the disk, so the first mode is a rigid translation: a one-DOF
    system of mass ``mass`` (disk + shaft + unbalance), stiffness ``stiffness`` = 2 k_b and damping
    ``damping`` = 2 c_b.  ``J_p > J_t`` of the disk leaves no forward conical critical speed, and
    the unbalance at the disk (centre node) does not excite the conical mode.
    """

    zeta: float = 0.01  # damping ratio of the translation mode
    unbalance_mass: float = 0.01  # kg
    eccentricity: float = 0.01  # m
    disk_mass: float = 10.0  # kg
    bearing_stiffness: float = 5e3  # N/m, each of the two bearings
    polar_inertia: float = 0.002  # kg m^2 (disk)
    diametral_inertia: float = 0.001  # kg m^2 (disk)
    length: float = 0.4
    radius: float = 0.02
    density: float = 100.0
    youngs_modulus: float = 2e14

    @property
    def mass(self) -> float:
        """Translating mass (kg): disk, shaft and unbalance."""
        shaft = self.density * math.pi * self.radius**2 * self.length
        return self.disk_mass + shaft + self.unbalance_mass

    @property
    def stiffness(self) -> float:
        return 2.0 * self.bearing_stiffness

    @property
    def damping(self) -> float:
        """Total damping (N s/m) giving ``zeta`` on the translation mode."""
        return 2.0 * self.zeta * math.sqrt(self.stiffness * self.mass)

    @property
    def omega(self) -> float:
        """Undamped natural frequency of the translation (rad/s)."""
        return math.sqrt(self.stiffness / self.mass)

    @property
    def omega_d(self) -> float:
        return self.omega * math.sqrt(1.0 - self.zeta**2)

    @property
    def eps_eff(self) -> float:
        """Mass-weighted eccentricity ``m_u eps / M`` (m)."""
        return self.unbalance_mass * self.eccentricity / self.mass

    def steady_radius(self, speed):
        """Steady orbit radius (m) at constant spin ``speed`` (rad/s): ``m_u eps W^2 / |k - M W^2 + i c W|``."""
        speed = np.asarray(speed, dtype=float)
        return self.unbalance_mass * self.eccentricity * speed**2 / np.hypot(
            self.stiffness - self.mass * speed**2, self.damping * speed
        )

    def resistive_torque(self, speed):
        """Steady resistive torque of the whirl (N m): ``c W A(W)^2`` (docs/verification.md)."""
        return self.damping * np.asarray(speed) * self.steady_radius(speed) ** 2

    def case(self, drive: dict, run: dict | None = None, order: int = 2, **extra) -> dict:
        cb = 0.5 * self.damping
        kb = self.bearing_stiffness
        half = 0.5 * self.length
        return {
            "material": {"density": self.density, "youngs_modulus": self.youngs_modulus},
            "shaft": {"length": self.length, "radius": self.radius, "elements": 2},
            "bearing": [{"z": z, "kxx": kb, "kyy": kb, "cxx": cb, "cyy": cb} for z in (0.0, self.length)],
            "disk": [
                {
                    "z": half,
                    "mass": self.disk_mass,
                    "polar_inertia": self.polar_inertia,
                    "diametral_inertia": self.diametral_inertia,
                }
            ],
            "unbalance": [{"z": half, "mass": self.unbalance_mass, "eccentricity": self.eccentricity}],
            "drive": drive,
            "model": {"order": order},
            "run": {"output_rate": 200.0, **(run or {})},
            **extra,
        }


@dataclass
class RunResult:
    """A finished ``run_case``: its summary and the time series of the file (SI)."""

    summary: RunSummary
    path: Path
    t: np.ndarray = field(repr=False)
    u: np.ndarray = field(repr=False)  # (time, node)
    v: np.ndarray = field(repr=False)
    speed: np.ndarray = field(repr=False)
    angle: np.ndarray = field(repr=False)
    energy: dict = field(repr=False)
    attrs: dict = field(repr=False)

    @property
    def radial(self) -> np.ndarray:
        return np.hypot(self.u, self.v)


def read_result(summary: RunSummary) -> RunResult:
    with h5py.File(summary.path, "r") as f:
        return RunResult(
            summary=summary,
            path=summary.path,
            t=f["time"][()],
            u=f["response/u"][()],
            v=f["response/v"][()],
            speed=f["spin/speed"][()],
            angle=f["spin/angle"][()],
            energy={name: f["energy"][name][()] for name in f["energy"]},
            attrs={k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()},
        )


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


def harmonic_fit(t: np.ndarray, x: np.ndarray, speed: float) -> np.ndarray:
    """Complex amplitudes ``X`` of ``x(t) = Re(X e^{i speed t})`` by least squares (columns of ``x``)."""
    basis = np.column_stack([np.cos(speed * t), -np.sin(speed * t)])
    coefficients = np.linalg.lstsq(basis, x, rcond=None)[0]
    return coefficients[0] + 1j * coefficients[1]


@pytest.fixture
def fit_harmonic():
    return harmonic_fit
