"""Assembly of the rotor model from a case: the operators the energies are built from.

The lateral vector ``x`` holds ``(u, v, phi, theta)`` of every node (``fem.dof``); the spin
angle ``psi`` is one extra unknown.  Shaft Gauss points and rigid disks are both *inertia
points*: a point ``k`` carries the weighted line properties of the shaft (weight x rho A,
rho I, 2 rho I, EI, EA) or the lumped properties of a disk (m, I_d, I_p, 0, 0), so a single
vectorised sum evaluates every energy of eqs 15, 16 and 21.  The constant matrices below are
the 2nd-order (linear) parts of those energies:

* ``mass``: ``1/2 x' M x = 1/2 sum_k [m (u'^2 + v'^2) + J_t (theta'^2 + phi'^2)]`` (eqs 15-16),
* ``stiffness``: ``1/2 x' K x = 1/2 sum_k EI (theta_z^2 + phi_z^2)`` (eq 21) plus bearings,
* ``spin_coupling`` ``S``: ``sum_k J_p theta_k phi_dot_k = x' S' x_dot`` (eq 15), whose
  skew part ``G = S - S'`` is the gyroscopic matrix: ``M x_dd + (C + psi_dot G) x_dot + K x = F``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .case import Case
from .errors import CaseError
from .fem import DOFS_PER_NODE, PHI, THETA, U, V, dof, gauss_interpolation
from .mesh import Mesh, build_mesh


@dataclass(frozen=True)
class InertiaPoints:
    """Shaft Gauss points followed by disks; fields are matrices on ``x``, properties per point.

    ``mass`` (kg), ``transverse`` and ``polar`` (kg m^2), ``bending`` (EI times the weight,
    N m^3) and ``axial`` (EA times the weight, N m) include the quadrature weight, so a point
    sum is the integral over the shaft.
    """

    u: np.ndarray
    v: np.ndarray
    theta: np.ndarray
    phi: np.ndarray
    dtheta: np.ndarray
    dphi: np.ndarray
    mass: np.ndarray
    transverse: np.ndarray
    polar: np.ndarray
    bending: np.ndarray
    axial: np.ndarray


@dataclass(frozen=True)
class Unbalances:
    """Point masses ``mass`` (kg) at radius ``eccentricity`` (m) and angle ``angle`` (rad) on ``node`` (0-based)."""

    node: np.ndarray
    mass: np.ndarray
    eccentricity: np.ndarray
    angle: np.ndarray


@dataclass(frozen=True)
class Bearings:
    """Linear bearings on ``node`` (0-based): ``stiffness`` (n, 2, 2) N/m and ``damping`` (n, 2, 2) N s/m.

    Bearing ``b`` puts the force ``-(stiffness[b] (u, v) + damping[b] (u_d, v_d))`` (N) on the shaft.
    """

    node: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray

    def forces(self, x: np.ndarray, xd: np.ndarray) -> np.ndarray:
        """Force (N) of each bearing on the shaft, (2, samples, bearings) for ``x, x_d`` (n_dofs, samples)."""
        u, v = dof(self.node, U), dof(self.node, V)
        uv, uvd = np.stack([x[u], x[v]]), np.stack([xd[u], xd[v]])  # (2, bearings, samples)
        force = -np.einsum("bij,jbs->ibs", self.stiffness, uv) - np.einsum("bij,jbs->ibs", self.damping, uvd)
        return np.swapaxes(force, 1, 2)


LOCAL, IMMOVABLE, FREE = range(3)
AXIAL_CONDITIONS = {"local": LOCAL, "immovable": IMMOVABLE, "free": FREE}
"""Codes of ``model.axial`` in the kernels: how the stretching energy of ``axial`` weights is summed."""


@dataclass(frozen=True)
class Stretching:
    """The order-4 membrane energy of the centre line under the axial condition ``kind`` (docs/model.md, sect. 10).

    With ``e_k = theta_k^2 + phi_k^2`` at the inertia points,

    * ``local`` (``w = 0`` everywhere, the paper): ``U = sum_k weight_k / 8 e_k^2``, ``weight = EA w`` (N m);
    * ``immovable`` (``w`` held at the outermost bearings, free between them and condensed):
      ``U = (sum_k weight_k e_k)^2 / 8`` with ``weight = w / sqrt(C)`` (sqrt(N m)) on the span between the
      outermost bearings, zero outside it, and ``C = int_span dz / EA`` (m/N) the span's axial compliance;
    * ``free`` (a floating bearing): ``U = 0``, ``weight = 0``.
    """

    kind: str
    weight: np.ndarray  # (p,) per inertia point


@dataclass(frozen=True)
class RotorModel:
    """Linear operators and inertia points of a rotor; everything in SI units."""

    mesh: Mesh
    points: InertiaPoints
    unbalances: Unbalances
    bearings: Bearings
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    spin_coupling: np.ndarray
    order: int
    stretching: Stretching  # the order-4 membrane energy under model.axial
    drive_inertia: float = 0.0  # kg m^2: motor rotor and coupling, rigidly coupled to the spin
    gravity: tuple[float, float] | None = None  # (g_x, g_y) m/s^2, or None: no weight

    @property
    def n_dofs(self) -> int:
        return self.mass.shape[0]

    @property
    def gyroscopic(self) -> np.ndarray:
        """``G = S - S'``: the lateral equations carry ``psi_dot G x_dot`` (from eq 15)."""
        return self.spin_coupling - self.spin_coupling.T

    @property
    def polar_inertia(self) -> float:
        """Polar moment of inertia of shaft, disks and unbalance masses about the bearing axis (kg m^2)."""
        u = self.unbalances
        return float(self.points.polar.sum() + np.sum(u.mass * u.eccentricity**2))

    @property
    def spin_inertia(self) -> float:
        """Everything the drive turns: ``polar_inertia`` plus the drive's own inertia (kg m^2)."""
        return self.polar_inertia + self.drive_inertia

    def weight(self) -> np.ndarray:
        """Consistent weight of shaft and disks (N on u, v; N m on phi, theta), zero without gravity.

        ``W = sum_k m_k (g_x N_u,k + g_y N_v,k)'``: the point sums are the integrals ``int rho A g N dz``
        of the Hermite shape functions (exact: 5 Gauss points) plus ``m_disk g`` at the disk nodes, which
        is ``M0`` applied to the rigid translation ``g`` (docs/model.md, sect. 11).  The unbalance
        masses' weight acts through their exact kinematics (``kernels.add_unbalances``).
        """
        if self.gravity is None:
            return np.zeros(self.n_dofs)
        gx, gy = self.gravity
        return self.points.u.T @ (gx * self.points.mass) + self.points.v.T @ (gy * self.points.mass)

    def linear_mass(self) -> np.ndarray:
        """Mass matrix of the linear model: shaft and disks plus the unbalance masses as point masses."""
        m = self.mass.copy()
        for node, mu in zip(self.unbalances.node, self.unbalances.mass):
            m[dof(node, U), dof(node, U)] += mu
            m[dof(node, V), dof(node, V)] += mu
        return m


def section_properties(outer: np.ndarray, inner: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Area ``A = pi (ro^2 - ri^2)`` (m^2) and diametral second moment ``I = pi (ro^4 - ri^4)/4`` (m^4)."""
    return np.pi * (outer**2 - inner**2), 0.25 * np.pi * (outer**4 - inner**4)


def _selector(n_rows: int, n_dofs: int, columns: np.ndarray) -> np.ndarray:
    rows = np.zeros((n_rows, n_dofs))
    rows[np.arange(n_rows), columns] = 1.0
    return rows


def build_points(case: Case, mesh: Mesh) -> InertiaPoints:
    """Shaft Gauss points (weighted line properties) followed by one point per disk."""
    g = gauss_interpolation(mesh.z)
    area, inertia = section_properties(mesh.outer_radius[g.element], mesh.inner_radius[g.element])
    rho, e = case.material.density, case.material.youngs_modulus
    w = g.weight

    disks = case.disk
    nodes = np.asarray(mesh.disk_nodes, dtype=int)
    n_dofs, n_disks = g.u.shape[1], len(disks)
    select = {c: _selector(n_disks, n_dofs, dof(nodes, c)) for c in (U, V, PHI, THETA)}
    zeros = np.zeros((n_disks, n_dofs))
    lumped = lambda attr: np.array([getattr(d, attr) for d in disks], dtype=float)  # noqa: E731

    return InertiaPoints(
        u=np.vstack([g.u, select[U]]),
        v=np.vstack([g.v, select[V]]),
        theta=np.vstack([g.theta, select[THETA]]),
        phi=np.vstack([g.phi, select[PHI]]),
        dtheta=np.vstack([g.dtheta, zeros]),
        dphi=np.vstack([g.dphi, zeros]),
        mass=np.concatenate([w * rho * area, lumped("mass")]),
        transverse=np.concatenate([w * rho * inertia, lumped("diametral_inertia")]),
        polar=np.concatenate([w * 2.0 * rho * inertia, lumped("polar_inertia")]),
        bending=np.concatenate([w * e * inertia, np.zeros(n_disks)]),
        axial=np.concatenate([w * e * area, np.zeros(n_disks)]),
    )


def span_weights(mesh: Mesh, n_points: int) -> np.ndarray:
    """Quadrature weight (m) of each inertia point between the outermost bearings; zero outside and at disks."""
    g = gauss_interpolation(mesh.z)
    bearing_z = mesh.z[list(mesh.bearing_nodes)]
    start, end = mesh.z[g.element], mesh.z[g.element + 1]  # bearings sit on nodes: elements are in or out
    inside = (start >= bearing_z.min()) & (end <= bearing_z.max())
    return np.concatenate([np.where(inside, g.weight, 0.0), np.zeros(n_points - g.weight.size)])


def build_stretching(kind: str, mesh: Mesh, points: InertiaPoints) -> Stretching:
    """The stretching weights of axial condition ``kind`` (``Stretching``); ``immovable`` needs a span."""
    if kind == "local":
        return Stretching(kind, points.axial)
    if kind == "free":
        return Stretching(kind, np.zeros_like(points.axial))
    span = span_weights(mesh, points.axial.size)
    if not span.any():
        raise CaseError('model.axial = "immovable" holds the shaft axially at its outermost bearings: '
                        "it needs bearings at two different positions")
    on_span = span > 0
    compliance = np.sum(span[on_span] ** 2 / points.axial[on_span])  # sum w / EA, with axial = EA w
    return Stretching(kind, span / np.sqrt(compliance))


def _gram(rows: np.ndarray, weights: np.ndarray, other: np.ndarray | None = None) -> np.ndarray:
    """``rows' diag(weights) other``: the matrix of a weighted point sum of two fields."""
    return rows.T @ (weights[:, None] * (rows if other is None else other))


def build_bearings(case: Case, mesh: Mesh) -> Bearings:
    """Bearing coefficients: force ``-[kxx kxy; kyx kyy] [u; v]`` and likewise for c."""
    return Bearings(
        node=np.asarray(mesh.bearing_nodes, dtype=int),
        stiffness=np.array([[[b.kxx, b.kxy], [b.kyx, b.kyy]] for b in case.bearing], dtype=float),
        damping=np.array([[[b.cxx, b.cxy], [b.cyx, b.cyy]] for b in case.bearing], dtype=float),
    )


def bearing_matrices(bearings: Bearings, n_dofs: int) -> tuple[np.ndarray, np.ndarray]:
    """Bearing stiffness and damping assembled on the ``(u, v)`` DOFs of their nodes."""
    k = np.zeros((n_dofs, n_dofs))
    c = np.zeros((n_dofs, n_dofs))
    for node, kb, cb in zip(bearings.node, bearings.stiffness, bearings.damping):
        i = [dof(node, U), dof(node, V)]
        k[np.ix_(i, i)] += kb
        c[np.ix_(i, i)] += cb
    return k, c


def build_model(case: Case) -> RotorModel:
    """Assemble the rotor model of a case (shaft, disks, bearings, unbalances, truncation order)."""
    mesh = build_mesh(case)
    p = build_points(case, mesh)
    n_dofs = DOFS_PER_NODE * mesh.n_nodes
    bearings = build_bearings(case, mesh)
    k_bearing, c_bearing = bearing_matrices(bearings, n_dofs)
    unbalances = Unbalances(
        node=np.asarray(mesh.unbalance_nodes, dtype=int),
        mass=np.array([u.mass for u in case.unbalance], dtype=float),
        eccentricity=np.array([u.eccentricity for u in case.unbalance], dtype=float),
        angle=np.array([u.angle for u in case.unbalance], dtype=float),
    )
    return RotorModel(
        mesh=mesh,
        points=p,
        unbalances=unbalances,
        bearings=bearings,
        mass=_gram(p.u, p.mass) + _gram(p.v, p.mass) + _gram(p.theta, p.transverse) + _gram(p.phi, p.transverse),
        stiffness=_gram(p.dtheta, p.bending) + _gram(p.dphi, p.bending) + k_bearing,
        damping=c_bearing,
        spin_coupling=_gram(p.phi, p.polar, p.theta),
        order=case.model.order,
        stretching=build_stretching(case.model.axial, mesh, p),
        drive_inertia=case.drive.inertia,
        gravity=case.model.gravity,
    )
