"""Cubic Hermite beam elements evaluated at Gauss points (paper eqs 23-30).

Each node carries four lateral degrees of freedom, ordered ``(u, v, phi, theta)``;
the axial displacement ``w`` is zero (axial rigidity) and the spin angle ``psi``
is one rigid-body unknown for the whole rotor (torsional rigidity), so neither is
interpolated here.  Euler-Bernoulli kinematics tie the rotations to the slopes:
``theta = du/dz`` and ``phi = -dv/dz``.

The functions return *interpolation matrices*: row ``k`` maps the global lateral
vector ``x`` to a field value at Gauss point ``k``, so every energy integral is a
weighted sum over rows, e.g. ``U_b = 1/2 sum_k w_k EI_k (B_theta' x)_k**2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class NodeDof:
    """One degree of freedom of a node: its ``name`` (the files' and keys' word), ``symbol`` and SI ``unit``."""

    name: str
    symbol: str
    unit: str
    meaning: str


NODE_DOFS = (
    NodeDof("u", "u", "m", "displacement in x"),
    NodeDof("v", "v", "m", "displacement in y"),
    NodeDof("phi", "φ", "rad", "rotation about x (φ = −∂v/∂z)"),
    NodeDof("theta", "θ", "rad", "rotation about y (θ = ∂u/∂z)"),
)
"""The lateral DOFs of every node, in their order in the global vector (scikit-fem's ``dofnames``)."""

DOFNAMES = tuple(d.name for d in NODE_DOFS)
DOF_UNITS = {d.name: d.unit for d in NODE_DOFS}
DOF_SYMBOLS = {d.name: d.symbol for d in NODE_DOFS}
DOFS_PER_NODE = len(NODE_DOFS)
U, V, PHI, THETA = range(DOFS_PER_NODE)
TRANSLATIONS = (U, V)
GAUSS_POINTS = 5  # exact for the degree-8 integrands of the 4th-order energies


def dof(node: int | np.ndarray, component: int) -> int | np.ndarray:
    """Global index of a lateral DOF; ``node`` is 0-based, ``component`` one of U, V, PHI, THETA.

    >>> dof(2, THETA)
    11
    """
    return DOFS_PER_NODE * node + component


def nodal(x: np.ndarray, component: int) -> np.ndarray:
    """The values of DOF ``component`` at every node, from global vectors ``x`` (DOFs on the last axis).

    >>> nodal(np.arange(8), V)
    array([1, 5])
    """
    return x[..., component::DOFS_PER_NODE]


def hermite(xi: np.ndarray, length: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cubic Hermite shape functions of eq 28 and their first and second z-derivatives.

    ``xi`` are local coordinates in [0, 1]; the result arrays have shape ``xi.shape + (4,)``
    with columns for ``(u_r, theta_r, u_s, theta_s)``.
    """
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
class GaussInterpolation:
    """Fields at the Gauss points of all elements, as matrices acting on the lateral vector.

    ``u, v`` deflections (m), ``theta, phi`` rotations (rad) and ``dtheta, dphi`` curvatures
    (1/m), each of shape ``(n_points, n_dofs)``; ``z`` positions (m) and ``weight`` quadrature
    weights (m, already scaled by the element Jacobian) of shape ``(n_points,)``;
    ``element`` the element index of every point.
    """

    u: np.ndarray
    v: np.ndarray
    theta: np.ndarray
    phi: np.ndarray
    dtheta: np.ndarray
    dphi: np.ndarray
    z: np.ndarray
    weight: np.ndarray
    element: np.ndarray


def gauss_interpolation(node_z: np.ndarray, points_per_element: int = GAUSS_POINTS) -> GaussInterpolation:
    """Interpolation matrices at ``points_per_element`` Gauss-Legendre points of every element.

    The xz-plane field uses eq 28 on ``(u, theta)``; the yz-plane field uses eq 29, i.e. the
    same functions with the rotation columns negated because ``phi = -dv/dz``.
    """
    node_z = np.asarray(node_z, dtype=float)
    n_elements = node_z.size - 1
    le = np.diff(node_z)
    gp, gw = np.polynomial.legendre.leggauss(points_per_element)
    xi = 0.5 * (gp + 1.0)
    n, dn, d2n = hermite(np.broadcast_to(xi, (n_elements, xi.size)), le[:, None])

    element = np.repeat(np.arange(n_elements), xi.size)
    rows = np.arange(element.size)
    first = DOFS_PER_NODE * element  # first DOF of the element's left node
    n_dofs = DOFS_PER_NODE * node_z.size

    def scatter(values: np.ndarray, components: tuple[int, int], signs: tuple[float, float]) -> np.ndarray:
        """Place the four shape-function columns on (deflection, rotation) of both nodes."""
        out = np.zeros((rows.size, n_dofs))
        values = values.reshape(rows.size, 4)
        deflection, rotation = components
        offsets = (deflection, rotation, DOFS_PER_NODE + deflection, DOFS_PER_NODE + rotation)
        for column, (offset, sign) in enumerate(zip(offsets, signs * 2)):
            out[rows, first + offset] = sign * values[:, column]
        return out

    xz, yz = (U, THETA), (V, PHI)
    return GaussInterpolation(
        u=scatter(n, xz, (1.0, 1.0)),
        theta=scatter(dn, xz, (1.0, 1.0)),
        dtheta=scatter(d2n, xz, (1.0, 1.0)),
        v=scatter(n, yz, (1.0, -1.0)),
        phi=scatter(-dn, yz, (1.0, -1.0)),
        dphi=scatter(-d2n, yz, (1.0, -1.0)),
        z=(node_z[:-1, None] + xi[None, :] * le[:, None]).ravel(),
        weight=(0.5 * gw[None, :] * le[:, None]).ravel(),
        element=element,
    )
