"""The Euler-Bernoulli beam: cubic Hermite shape functions (paper eqs 28-29), rotation = slope.

The paper's element: the section stays normal to the centre line, so ``rotation = d deflection / dz``
and there is no shear energy.  Its energies are derived at ``model.order`` 2 and 4 (docs/model.md,
sects. 2-3).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from .base import PlaneFields

if TYPE_CHECKING:
    import numpy as np


def hermite(xi: np.ndarray, length: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cubic Hermite shape functions of eq 28 and their first and second z-derivatives.

    ``xi`` are local coordinates in [0, 1]; the result arrays have shape ``xi.shape + (4,)``
    with columns for ``(u_r, theta_r, u_s, theta_s)``.
    """
    import numpy as np  # on first use: the case schema reads ELEMENTS and stays free of numpy

    xi = np.asarray(xi, dtype=float)
    le = np.asarray(length, dtype=float)[..., None]
    x = xi[..., None]
    n = np.concatenate(
        [1 - 3 * x**2 + 2 * x**3, (x - 2 * x**2 + x**3) * le, 3 * x**2 - 2 * x**3, (x**3 - x**2) * le], axis=-1
    )
    dn = np.concatenate(
        [(-6 * x + 6 * x**2) / le, 1 - 4 * x + 3 * x**2, (6 * x - 6 * x**2) / le, 3 * x**2 - 2 * x], axis=-1
    )
    d2n = np.concatenate([(-6 + 12 * x) / le**2, (-4 + 6 * x) / le, (6 - 12 * x) / le**2, (6 * x - 2) / le], axis=-1)
    return n, dn, d2n


@dataclass(frozen=True)
class EulerBernoulli:
    """``shaft.beam = "euler-bernoulli"``: Hermite deflection, its slope as the rotation, no shear."""

    name: str = "euler-bernoulli"
    shear_deformable: bool = False
    orders: tuple[int, ...] = (2, 4)
    not_derived: str = ""

    def plane_fields(self, xi: np.ndarray, length: np.ndarray, shear_parameter: np.ndarray) -> PlaneFields:
        """``hermite`` at ``xi``: deflection, slope (the rotation) and curvature; ``shear_parameter`` is unused."""
        n, dn, d2n = hermite(xi, length)
        return PlaneFields(deflection=n, rotation=dn, curvature=d2n, shear=None)
