"""Helpers shared by the benchmark scripts (run by hand); importable in the project's and ROSS's venvs."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path


def ross_shaft_and_bearings(rs, data: dict) -> tuple[list, list]:
    """The paper rotor's uniform Euler-Bernoulli shaft elements and linear bearings in ROSS (module ``rs``).

    ``data`` holds ``density`` (kg/m^3), ``youngs_modulus`` (Pa), ``length``, ``radius`` (m),
    ``elements`` and ``bearings`` (``node`` 0-based, ``kxx``, ``kyy`` N/m, ``cxx``, ``cyy`` N s/m).
    Poisson's ratio only sets the shear modulus, which Euler-Bernoulli elements do not use.
    """
    material = rs.Material(name="aluminium", rho=data["density"], E=data["youngs_modulus"], Poisson=0.33)
    element_length = data["length"] / data["elements"]
    shaft = [
        rs.ShaftElement(
            L=element_length, idl=0.0, odl=2 * data["radius"], material=material,
            shear_effects=False, rotary_inertia=True, gyroscopic=True,
        )
        for _ in range(data["elements"])
    ]
    bearings = [
        rs.BearingElement(n=b["node"], kxx=b["kxx"], kyy=b["kyy"], cxx=b["cxx"], cyy=b["cyy"])
        for b in data["bearings"]
    ]
    return shaft, bearings


def count_steps() -> dict:
    """Count DOP853/RK45 steps by wrapping scipy's step implementation; returns the counter ``{"n": ...}``."""
    from scipy.integrate._ivp import rk

    counter = {"n": 0}
    for solver in (rk.DOP853, rk.RK45):
        original = solver._step_impl

        def counted(self, _original=original):
            counter["n"] += 1
            return _original(self)

        solver._step_impl = counted
    return counter


def rotor_spec(case) -> dict:
    """The uniform rotor's parameters that the ROSS side needs (0-based nodes), from a resolved case."""
    return {
        "length": case.shaft.length, "radius": case.shaft.radius, "elements": case.shaft.elements,
        "density": case.material.density, "youngs_modulus": case.material.youngs_modulus,
        "bearings": [{"node": b.node - 1, "kxx": b.kxx, "kyy": b.kyy, "cxx": b.cxx, "cyy": b.cyy}
                     for b in case.bearing],
        "unbalances": [{"node": u.node - 1, "mass": u.mass, "eccentricity": u.eccentricity, "angle": u.angle}
                       for u in case.unbalance],
    }


def ross_child(script: str | Path, flag: str, spec: dict, ross_python: str, cwd: str | Path) -> dict:
    """Run ``script flag`` under ROSS's interpreter with ``spec`` as JSON on stdin; its last stdout line as JSON."""
    child = subprocess.run([ross_python, str(Path(script).resolve()), flag], input=json.dumps(spec),
                           capture_output=True, text=True, check=True, cwd=cwd)
    return json.loads(child.stdout.strip().splitlines()[-1])  # ROSS's imports print banners first
