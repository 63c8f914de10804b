"""The beam elements' operators: interpolation, symmetry, rigid-body null space, exact statics (docs/model.md, sect. 13)."""

import numpy as np
import pytest

from rotorsweep.rotor.case import case_from_dict
from rotorsweep.rotor.elements import ELEMENTS
from rotorsweep.rotor.elements.euler_bernoulli import hermite
from rotorsweep.rotor.fem import PHI, THETA, U, V, dof
from rotorsweep.rotor.model import build_model, section_properties, shaft_stiffness, shear_coefficient

E, RHO, NU = 2.0e11, 7800.0, 0.3
G = E / (2.0 * (1.0 + NU))
XI = np.linspace(0.0, 1.0, 11)


def stepped_model(beam: str, order: int = 2):
    """A stepped, partly hollow shaft (two sections, a disk) on soft bearings: no symmetry to hide a sign."""
    case = {
        "material": {"density": RHO, "youngs_modulus": E, "poisson_ratio": NU},
        "shaft": {"beam": beam, "section": [{"length": 0.3, "radius": 0.04, "elements": 3},
                                            {"length": 0.2, "radius": 0.03, "inner_radius": 0.015, "elements": 2}]},
        "bearing": [{"z": 0.0, "kxx": 1e6, "kyy": 2e6}, {"z": 0.5, "kxx": 1e6, "kyy": 2e6}],
        "disk": [{"z": 0.3, "mass": 3.0, "polar_inertia": 0.02, "diametral_inertia": 0.01}],
        "model": {"order": order},
    }
    return build_model(case_from_dict(case))


@pytest.mark.parametrize("name", list(ELEMENTS))
def test_shape_functions_interpolate_the_nodal_values(name):
    """At xi = 0 and 1 the deflection and rotation columns are the unit vectors of their nodal values."""
    fields = ELEMENTS[name].plane_fields(np.array([[0.0, 1.0]]), np.array([[0.7]]), np.array([[0.4]]))
    np.testing.assert_allclose(fields.deflection[0], [[1, 0, 0, 0], [0, 0, 1, 0]], atol=1e-15)
    np.testing.assert_allclose(fields.rotation[0], [[0, 1, 0, 0], [0, 0, 0, 1]], atol=1e-15)


def test_timoshenko_fields_are_consistent_and_reduce_to_hermite():
    """shear = dw/dz - rotation and curvature = d rotation/dz (finite differences); Phi = 0 is the Hermite element."""
    length, phi, h = np.array([[0.7]]), np.array([[0.4]]), 1e-6
    f = ELEMENTS["timoshenko"].plane_fields(XI[None, :], length, phi)
    ahead = ELEMENTS["timoshenko"].plane_fields(XI[None, :] + h, length, phi)
    behind = ELEMENTS["timoshenko"].plane_fields(XI[None, :] - h, length, phi)
    slope = (ahead.deflection - behind.deflection) / (2 * h * 0.7)
    np.testing.assert_allclose(f.shear, slope - f.rotation, atol=1e-8)
    np.testing.assert_allclose(f.curvature, (ahead.rotation - behind.rotation) / (2 * h * 0.7), atol=1e-6)
    zero = ELEMENTS["timoshenko"].plane_fields(XI[None, :], length, np.zeros((1, 1)))
    n, dn, d2n = hermite(XI[None, :], length)
    for got, want in ((zero.deflection, n), (zero.rotation, dn), (zero.curvature, d2n)):
        np.testing.assert_allclose(got, want, atol=1e-14)
    np.testing.assert_array_equal(zero.shear, 0.0)


@pytest.mark.parametrize("name", list(ELEMENTS))
def test_mass_and_stiffness_are_symmetric_and_definite(name):
    m = stepped_model(name)
    np.testing.assert_allclose(m.mass, m.mass.T, rtol=0, atol=1e-12 * np.abs(m.mass).max())
    np.testing.assert_allclose(m.stiffness, m.stiffness.T, rtol=0, atol=1e-12 * np.abs(m.stiffness).max())
    assert np.linalg.eigvalsh(m.mass).min() > 0
    assert np.linalg.eigvalsh(m.stiffness).min() > 0  # the bearings hold the rigid-body modes


@pytest.mark.parametrize("name", list(ELEMENTS))
def test_rigid_body_motions_are_the_null_space_of_the_shaft_stiffness(name):
    """Translation and rotation of the whole shaft in both planes strain nothing; 4 zero eigenvalues, no more."""
    m = stepped_model(name)
    k = shaft_stiffness(m.points)
    z, n = m.mesh.z, m.mesh.n_nodes
    rigid = np.zeros((4, m.n_dofs))
    rigid[0, dof(np.arange(n), U)] = 1.0
    rigid[1, dof(np.arange(n), V)] = 1.0
    rigid[2, dof(np.arange(n), U)], rigid[2, dof(np.arange(n), THETA)] = z, 1.0  # theta = du/dz
    rigid[3, dof(np.arange(n), V)], rigid[3, dof(np.arange(n), PHI)] = z, -1.0  # phi = -dv/dz
    scale = np.abs(k).max()
    np.testing.assert_allclose(k @ rigid.T, 0.0, atol=1e-11 * scale)
    eigenvalues = np.linalg.eigvalsh(k)
    assert np.sum(np.abs(eigenvalues) < 1e-9 * scale) == 4


def test_gyroscopic_matrix_is_skew_and_couples_the_planes():
    m = stepped_model("timoshenko")
    np.testing.assert_allclose(m.gyroscopic, -m.gyroscopic.T, atol=0)
    assert np.abs(m.gyroscopic[np.ix_(dof(np.arange(6), PHI), dof(np.arange(6), THETA))]).max() > 0


@pytest.mark.parametrize("slenderness", [1.0, 5.0])
def test_one_element_cantilever_is_exact(slenderness):
    """Tip load P on a clamped end: P L^3 / (3 EI) + P L / (kappa G A) with one element (exact statics)."""
    radius = 0.05
    length = slenderness * 2.0 * radius
    case = {"material": {"density": RHO, "youngs_modulus": E, "shear_modulus": G},
            "shaft": {"length": length, "radius": radius, "elements": 1, "beam": "timoshenko"},
            "bearing": [{"z": 0.0, "kxx": 0.0, "kyy": 0.0}], "model": {"order": 2}}
    k = shaft_stiffness(build_model(case_from_dict(case)).points)
    free = [dof(1, U), dof(1, THETA)]
    tip = np.linalg.solve(k[np.ix_(free, free)], [1.0, 0.0])[0]
    area, inertia = section_properties(np.asarray(radius), np.asarray(0.0))
    kappa = shear_coefficient(np.asarray(radius), np.asarray(0.0), NU)
    np.testing.assert_allclose(tip, length**3 / (3 * E * inertia) + length / (kappa * G * area), rtol=1e-12)


def test_shear_coefficient_limits():
    """Hutchinson's kappa: solid 6 (1+nu)^2 / (7 + 12 nu + 4 nu^2), thin tube (1 + nu) / (2 + nu)."""
    for nu in (0.0, 0.3, 0.49):
        np.testing.assert_allclose(shear_coefficient(np.array(1.0), np.array(0.0), nu),
                                   6 * (1 + nu) ** 2 / (7 + 12 * nu + 4 * nu**2), rtol=1e-15)
        np.testing.assert_allclose(shear_coefficient(np.array(1.0), np.array(1.0 - 1e-9), nu),
                                   (1 + nu) / (2 + nu), rtol=1e-8)

