"""The protocol every beam element meets (``BeamElement``) and the fields it returns (``PlaneFields``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    import numpy as np


@dataclass(frozen=True)
class PlaneFields:
    """Shape functions of one bending plane, each of shape ``xi.shape + (4,)`` on ``(w_r, beta_r, w_s, beta_s)``.

    ``deflection`` (1 or m per unit nodal value), ``rotation`` (rad), ``curvature`` (1/m) and ``shear``
    (rad; None without shear deformation).
    """

    deflection: np.ndarray
    rotation: np.ndarray
    curvature: np.ndarray
    shear: np.ndarray | None


class BeamElement(Protocol):
    """What a beam element gives the model (``ELEMENTS``)."""

    name: str  # the value of shaft.beam
    shear_deformable: bool  # whether it takes a shear parameter and has a shear energy
    orders: tuple[int, ...]  # the model.order values its energies are derived for
    not_derived: str  # why the other orders are not (the case error's reason); "" when all are

    def plane_fields(self, xi: np.ndarray, length: np.ndarray, shear_parameter: np.ndarray) -> PlaneFields:
        """Shape functions at ``xi`` (elements, points) of elements of ``length`` (elements, 1) m and shear
        parameter ``Phi = 12 EI / (kappa G A L^2)`` (elements, 1); an element without shear ignores it."""
