"""Beam elements as data: the shape functions of one bending plane, chosen by the case key ``shaft.beam``.

An element is a 2-node interpolation of one bending plane on the nodal values
``(w_r, beta_r, w_s, beta_s)``: the deflection ``w`` and the rotation ``beta`` of the cross-section
at the left (r) and right (s) node.  It gives, at local coordinates ``xi`` in [0, 1],

* ``deflection`` (the translational mass and the weight),
* ``rotation`` (rotary inertia, the gyroscopic coupling, the order-4 inertia and stretching),
* ``curvature = d rotation / dz`` (the bending energy ``EI curvature^2``),
* ``shear = d deflection / dz - rotation`` (the shear energy ``kappa G A shear^2``), or None when the
  element has no shear deformation.

``fem.gauss_interpolation`` places the plane's columns on ``(u, theta)`` (xz plane) and on
``(v, -phi)`` (yz plane) of the global vector, and ``model.build_points`` weights the fields with the
section properties.  Adding an element is one module here and one row of ``ELEMENTS``
(docs/architecture.md).  The case schema takes ``shaft.beam``'s choices and each element's derived
orders from ``ELEMENTS``, so the elements load numpy only when their shape functions are called.
"""

from __future__ import annotations

from .base import BeamElement, PlaneFields
from .euler_bernoulli import EulerBernoulli
from .timoshenko import Timoshenko

ELEMENTS: dict[str, BeamElement] = {element.name: element for element in (EulerBernoulli(), Timoshenko())}
"""The beam elements by the value of ``shaft.beam`` (their ``name``)."""

__all__ = ["ELEMENTS", "BeamElement", "PlaneFields"]
