"""The Timoshenko beam: shear deformation and rotary inertia, cubic interpolation (docs/model.md, sect. 13).

The section rotation ``beta`` is a field of its own; the shear strain ``gamma = dw/dz - beta`` carries the
energy ``1/2 kappa G A gamma^2``.  The shape functions are those that solve the element's static
equations without distributed load exactly, ``(kappa G A gamma)' = 0`` and ``EI beta'' + kappa G A gamma = 0``:
``w`` is cubic, ``gamma`` constant, ``beta = w' - gamma`` quadratic.  With ``D = 1 + Phi`` and
``Phi = 12 EI / (kappa G A L^2)`` (the shear parameter of the element),

    w    = [1 + Phi (1 - xi) - 3 xi^2 + 2 xi^3,  L (xi - 2 xi^2 + xi^3 + Phi/2 (xi - xi^2)),
            Phi xi + 3 xi^2 - 2 xi^3,            L (xi^3 - xi^2 - Phi/2 (xi - xi^2))] / D
    beta = [6 (xi^2 - xi) / L,  1 - 4 xi + 3 xi^2 + Phi (1 - xi),  -6 (xi^2 - xi) / L,  3 xi^2 - 2 xi + Phi xi] / D
    gamma = Phi [-1 / L, -1/2, 1 / L, -1/2] / D

on ``(w_r, beta_r, w_s, beta_s)``.  ``Phi = 0`` is the Hermite element.  Only ``model.order = 2`` is
derived for it: the order-4 stretching and inertia terms of docs/model.md (sects. 2-3) take the section
rotation for the slope of the centre line, which shear makes two different fields.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from .base import PlaneFields

if TYPE_CHECKING:
    import numpy as np


@dataclass(frozen=True)
class Timoshenko:
    """``shaft.beam = "timoshenko"``: shear-deformable, the shear parameter per element."""

    name: str = "timoshenko"
    shear_deformable: bool = True
    orders: tuple[int, ...] = (2,)
    not_derived: str = ("the order-4 stretching and inertia terms are derived for Euler-Bernoulli kinematics "
                        "(section rotation = centre-line slope), which shear breaks (docs/model.md, sect. 13)")

    def plane_fields(self, xi: np.ndarray, length: np.ndarray, shear_parameter: np.ndarray) -> PlaneFields:
        """The module docstring's ``w``, ``beta``, ``d beta / dz`` and ``gamma`` at ``xi``."""
        import numpy as np  # on first use: the case schema reads ELEMENTS and stays free of numpy

        x = np.asarray(xi, dtype=float)[..., None]
        le = np.asarray(length, dtype=float)[..., None]
        phi = np.asarray(shear_parameter, dtype=float)[..., None]
        d = 1.0 + phi
        bubble = x - x**2  # the shear part of the rotation columns' deflection
        deflection = np.concatenate([
            1 + phi * (1 - x) - 3 * x**2 + 2 * x**3,
            le * (x - 2 * x**2 + x**3 + 0.5 * phi * bubble),
            phi * x + 3 * x**2 - 2 * x**3,
            le * (x**3 - x**2 - 0.5 * phi * bubble),
        ], axis=-1) / d
        rotation = np.concatenate([
            -6 * bubble / le,
            1 - 4 * x + 3 * x**2 + phi * (1 - x),
            6 * bubble / le,
            3 * x**2 - 2 * x + phi * x,
        ], axis=-1) / d
        curvature = np.concatenate([
            (12 * x - 6) / le**2,
            (6 * x - 4 - phi) / le,
            (6 - 12 * x) / le**2,
            (6 * x - 2 + phi) / le,
        ], axis=-1) / d
        one = np.ones_like(x)
        shear = phi * np.concatenate([-one / le, -0.5 * one, one / le, -0.5 * one], axis=-1) / d
        return PlaneFields(deflection=deflection, rotation=rotation, curvature=curvature, shear=shear)
