"""Modal analysis against closed-form truths: beams, springs, disks, the paper's Table 3, Campbell diagrams."""

import numpy as np
import pytest

from rotors import PAPER_CASE as PAPER
from rotors import TABLE3
from rotorsweep.analysis import modal
from rotorsweep.rotor.case import case_from_dict, load_case
from rotorsweep.rotor.model import build_model, section_properties

STEEL = {"density": 7800.0, "youngs_modulus": 2e11}


PINNED = 1e11  # N/m: stiff enough that the bearing compliance shifts frequencies by < 1e-6 (see below)


FREE_FREE_BETA_L = np.array([4.730040744862704, 7.853204624095838, 10.99560783800167])


def rotor(*, elements=10, length=1.0, radius=0.02, material=STEEL, k=0.0, kyy=None, disk=(), shaft=None):
    """A shaft with an undamped bearing (stiffness kxx = k, kyy, N/m) at each end."""
    kyy = k if kyy is None else kyy
    ends = [{"z": z, "kxx": k, "kyy": kyy} for z in (0.0, length)]
    shaft = shaft or {"length": length, "radius": radius, "elements": elements}
    return build_model(case_from_dict({"material": material, "shaft": shaft, "bearing": ends, "disk": list(disk)}))


def paper():
    return build_model(load_case(PAPER))


def eigen_rounding(every: np.ndarray, frequencies: np.ndarray) -> np.ndarray:
    """How far rounding may move two computed ``frequencies`` (rad/s) apart, relative: a backward-stable
    symmetric eigen-solver errs by about ``eps w_max^2`` in ``w^2`` (``w_max``: the largest of ``every``),
    so ``eps w_max^2 / (2 w^2)`` in ``w`` for each of the two."""
    return np.finfo(float).eps * np.max(every) ** 2 / np.asarray(frequencies) ** 2


def pairs(frequencies: np.ndarray) -> np.ndarray:
    """One value of each (equal) pair of lateral frequencies."""
    return frequencies[::2]


def rayleigh_pinned(n: np.ndarray, length: float, outer: float, inner: float = 0.0, speed: float = 0.0, sign=1):
    """Exact pinned-pinned Rayleigh beam (bending + rotary and polar inertia), mode sin(n pi z / L).

    With ``kappa = n pi / L`` and ``r^2 = I/A``: ``(1 + kappa^2 r^2) w^2 - sign 2 kappa^2 r^2 Omega w
    - (E/rho) kappa^4 r^2 = 0``; ``sign = +1`` is the forward, ``-1`` the backward whirl.
    """
    area, inertia = section_properties(np.asarray(outer), np.asarray(inner))
    kappa, r2 = n * np.pi / length, inertia / area
    a, b = 1.0 + kappa**2 * r2, -sign * 2.0 * kappa**2 * r2 * speed
    c = -STEEL["youngs_modulus"] / STEEL["density"] * kappa**4 * r2
    return (-b + np.sqrt(b**2 - 4 * a * c)) / (2 * a)


# --- natural frequencies at rest -------------------------------------------------------------


def test_free_free_beam_matches_euler_bernoulli():
    """Zero-stiffness bearings: 4 rigid-body zeros, then (beta L)^2 sqrt(EI / rho A) / L^2 in pairs.

    r/L = 1e-3 keeps the rotary inertia the model includes below 1e-5 of the frequencies.  Each pair is
    one double eigenvalue, apart only by the eigen-solver's rounding (2.5e-10 relative for the first
    here, as :func:`eigen_rounding` bounds it): allowed 20 x that.
    """
    radius = 1e-3
    w = modal.natural_frequencies(rotor(elements=20, radius=radius))
    area, inertia = section_properties(np.array(radius), np.array(0.0))
    exact = FREE_FREE_BETA_L**2 * np.sqrt(STEEL["youngs_modulus"] * inertia / (STEEL["density"] * area))
    assert np.all(w[:4] < 1e-5 * w[4])
    np.testing.assert_allclose(w[4:10:2], exact, rtol=1e-3)
    assert np.all(np.abs(w[5:10:2] / w[4:10:2] - 1) <= 20 * eigen_rounding(w, w[4:10:2]))


def test_pinned_pinned_shaft_matches_rayleigh_beam():
    """Stiff end bearings: the shaft's modal stiffness (~pi^4 EI / 2L^3 = 1e5 N/m) is 1e-6 of PINNED."""
    w = pairs(modal.natural_frequencies(rotor(k=PINNED, elements=20)))[:4]
    np.testing.assert_allclose(w, rayleigh_pinned(np.arange(1, 5), 1.0, 0.02), rtol=1e-3)


def test_hollow_shaft_frequency_follows_sqrt_i_over_a():
    """A bore changes w through r^2 = I/A = (ro^2 + ri^2)/4, as the closed form predicts."""
    hollow = {"section": [{"length": 1.0, "radius": 0.02, "inner_radius": 0.015, "elements": 10}]}
    w = pairs(modal.natural_frequencies(rotor(k=PINNED, shaft=hollow)))[:3]
    np.testing.assert_allclose(w, rayleigh_pinned(np.arange(1, 4), 1.0, 0.02, 0.015), rtol=1e-3)
    solid = pairs(modal.natural_frequencies(rotor(k=PINNED)))[:3]
    assert np.all(w > 1.2 * solid)  # sqrt((0.02^2 + 0.015^2) / 0.02^2) = 1.25


def test_two_identical_sections_equal_the_uniform_shaft():
    """The same matrices up to rounding: the frequencies agree to 20 x the eigen-solver's rounding
    (:func:`eigen_rounding`, 1e-10 relative for the first pair)."""
    half = {"length": 0.5, "radius": 0.02, "elements": 5}
    stepped = modal.natural_frequencies(rotor(k=1e6, shaft={"section": [half, half]}))
    uniform = modal.natural_frequencies(rotor(k=1e6))
    assert np.all(np.abs(stepped[:12] / uniform[:12] - 1) <= 20 * eigen_rounding(uniform, uniform[:12]))


def test_rigid_shaft_on_soft_springs():
    """Very stiff shaft (E x 1000) on k = 1e3 N/m: sqrt(2k/M) and sqrt(k L^2/2 / I_t), I_t = M L^2/12 + M r^2/4."""
    length, radius, density = 1.2, 0.025, 2700.0
    stiff = {"density": density, "youngs_modulus": 7e13}
    model = rotor(length=length, radius=radius, elements=4, k=1e3, material=stiff)
    mass = density * np.pi * radius**2 * length
    transverse = mass * length**2 / 12 + mass * radius**2 / 4
    w = modal.natural_frequencies(model)
    np.testing.assert_allclose(w[:2], np.sqrt(2e3 / mass), rtol=1e-5)
    np.testing.assert_allclose(w[2:4], np.sqrt(1e3 * length**2 / 2 / transverse), rtol=1e-5)


def test_frequency_error_falls_at_the_hermite_rate():
    """First free-free bending frequency with 4, 8, 16, 32 elements: error ~ h^4 (cubic Hermite)."""
    radius = 1e-5  # rotary inertia below 1e-9 relative: the error is the discretisation's alone
    area, inertia = section_properties(np.array(radius), np.array(0.0))
    exact = FREE_FREE_BETA_L[0] ** 2 * np.sqrt(STEEL["youngs_modulus"] * inertia / (STEEL["density"] * area))
    elements = np.array([4, 8, 16, 32])
    first = [modal.natural_frequencies(rotor(elements=int(n), radius=radius))[4] for n in elements]
    error = np.array(first) / exact - 1
    assert np.all(error > 0)  # consistent mass: the FEM frequency is an upper bound
    rate = np.polyfit(np.log(1.0 / elements), np.log(error), 1)[0]  # slope of log(error) against log(h)
    assert rate >= 3.5, (rate, error)


def test_midspan_disk_lowers_the_first_frequency_to_the_lumped_estimate():
    """Disk of 100 shaft masses at mid-span, pinned ends: w^2 = 48 EI / L^3 / (m_d + 17/35 m_s) (Rayleigh)."""
    radius = 0.01
    area, inertia = section_properties(np.array(radius), np.array(0.0))
    shaft_mass = STEEL["density"] * area
    disk = {"z": 0.5, "mass": 100 * shaft_mass, "polar_inertia": 0.0, "diametral_inertia": 0.0}
    w = modal.natural_frequencies(rotor(radius=radius, k=PINNED, disk=[disk]))[0]
    estimate = np.sqrt(48 * STEEL["youngs_modulus"] * inertia / (disk["mass"] + 17 / 35 * shaft_mass))
    np.testing.assert_allclose(w, estimate, rtol=1e-3)
    assert w < 0.2 * modal.natural_frequencies(rotor(radius=radius, k=PINNED))[0]


def test_paper_rotor_matches_table3():
    w = modal.natural_frequencies(paper())[:8]
    np.testing.assert_allclose(w[::2], TABLE3, rtol=2e-3)
    np.testing.assert_allclose(w[1::2], TABLE3, rtol=2e-3)


def test_isotropic_bearings_give_equal_pairs_and_anisotropic_ones_split_them():
    """An isotropic pair is one double eigenvalue, computed apart only by rounding: a backward-stable
    symmetric solver errs by about ``eps w_max^2`` in ``w^2``, so ``eps w_max^2 / (2 w^2)`` relative in
    ``w`` for each of the two (3e-10 for the first pair here; they came out 1e-10 apart).  Allowed:
    20 x ``eps w_max^2 / w^2``, still 1e-6 of the 5 % that anisotropy splits them by."""
    every = modal.natural_frequencies(rotor(k=1e5))
    iso, aniso = every[:4], modal.natural_frequencies(rotor(k=1e5, kyy=2e5))[:4]
    rounding = np.finfo(float).eps * every[-1] ** 2 / iso[::2] ** 2
    assert np.all(np.abs(iso[1::2] / iso[::2] - 1) <= 20 * rounding)
    assert np.all(20 * rounding < 1e-6 * 0.05)
    assert np.all(aniso[1::2] / aniso[::2] - 1 > 0.05)
    at_rest = modal.campbell(rotor(k=1e5, kyy=2e5), [0.0, 500.0], 4)
    assert np.all(at_rest.whirl[0] == 0)  # planar orbits: no whirl sense without spin
    assert np.all(at_rest.whirl[1] != 0)


# --- whirl, Campbell diagram, critical speeds ------------------------------------------------


def test_whirl_direction_is_the_orbit_sense():
    """x = Re(X e^{i w t}): U = 1, V = -i is x = cos, y = sin, counter-clockwise, forward for spin > 0."""
    shape = np.zeros((3, 8), dtype=complex)
    shape[:, [0, 4]] = 1.0
    shape[0, [1, 5]], shape[1, [1, 5]], shape[2, [1, 5]] = -1j, 1j, 0.5
    np.testing.assert_array_equal(modal.whirl_direction(shape), [1, -1, 0])
    np.testing.assert_allclose(modal.orbit_sense(shape), [1.0, -1.0, 0.0])


def test_spinning_pinned_shaft_splits_forward_up_backward_down():
    """Against the exact spinning Rayleigh beam with pinned ends (polar inertia 2 rho I)."""
    speeds = np.linspace(0.0, 3000.0, 16)
    c = modal.campbell(rotor(k=PINNED), speeds, 4)
    first = c.frequency[:, :2]
    forward = first[:, c.whirl[-1, :2] > 0][:, 0]
    backward = first[:, c.whirl[-1, :2] < 0][:, 0]
    assert np.all(np.diff(forward) > 0) and np.all(np.diff(backward) < 0)
    assert np.all(np.diff(forward - backward) > 0)
    np.testing.assert_allclose(forward, rayleigh_pinned(1, 1.0, 0.02, speed=speeds, sign=1), rtol=1e-3)
    np.testing.assert_allclose(backward, rayleigh_pinned(1, 1.0, 0.02, speed=speeds, sign=-1), rtol=1e-3)
    split = forward - backward
    exact = np.diff(rayleigh_pinned(1, 1.0, 0.02, speed=speeds, sign=np.array([[-1], [1]])), axis=0)[0]
    np.testing.assert_allclose(split[1:], exact[1:], rtol=1e-2)


class TestRigidDiskRotor:
    """A rigid (E x 1e4) shaft with a disk at mid-span on two springs k, undamped.

    As one rigid body (mass M, transverse and polar inertia I_t, I_p about the centre, both
    including the shaft's) the cylindrical mode is w^2 = 2k/M for every spin, and the conical
    one solves I_t w^2 -+ I_p Omega w - k L^2/2 = 0 (- forward, + backward), so the 1X critical
    speeds are sqrt(2k/M) twice, sqrt(k L^2/2 / (I_t + I_p)) backward and
    sqrt(k L^2/2 / (I_t - I_p)) forward.  The shaft's flexibility changes them by < 1e-7.
    """

    LENGTH, RADIUS, K = 1.0, 0.02, 1e3
    DISK = {"z": 0.5, "mass": 10.0, "polar_inertia": 0.2, "diametral_inertia": 0.5}

    def model(self):
        stiff = {"density": STEEL["density"], "youngs_modulus": 2e15}
        return rotor(elements=2, length=self.LENGTH, radius=self.RADIUS, k=self.K, material=stiff, disk=[self.DISK])

    def tolerance(self, frequencies: np.ndarray) -> np.ndarray:
        """Relative: the shaft's flexibility (< 1e-7) plus 20 x the eigen-solver's rounding, which this
        stiff shaft makes large (:func:`eigen_rounding`: 1.2e-6 for the cylindrical mode)."""
        return 1e-7 + 20 * eigen_rounding(modal.natural_frequencies(self.model()), frequencies)

    def assert_close(self, actual: np.ndarray, expected: np.ndarray) -> None:
        np.testing.assert_array_less(np.abs(np.asarray(actual) / expected - 1), self.tolerance(expected))

    def rigid_body(self):
        area, inertia = section_properties(np.array(self.RADIUS), np.array(0.0))
        shaft = STEEL["density"] * area * self.LENGTH
        mass = self.DISK["mass"] + shaft
        rotary = STEEL["density"] * inertia * self.LENGTH  # = shaft mass x r^2 / 4
        transverse = self.DISK["diametral_inertia"] + shaft * self.LENGTH**2 / 12 + rotary
        polar = self.DISK["polar_inertia"] + 2 * STEEL["density"] * inertia * self.LENGTH
        return mass, transverse, polar, self.K * self.LENGTH**2 / 2

    def test_campbell_follows_the_analytic_branches_through_a_crossing(self):
        mass, transverse, polar, k_tilt = self.rigid_body()
        speeds = np.linspace(0.0, 300.0, 31)  # the backward conical branch drops below the cylindrical
        c = modal.campbell(self.model(), speeds, 4)
        root = np.sqrt((polar * speeds) ** 2 + 4 * transverse * k_tilt)
        conical = {1: (polar * speeds + root) / (2 * transverse), -1: (-polar * speeds + root) / (2 * transverse)}
        self.assert_close(c.frequency[:, :2], np.full((speeds.size, 2), np.sqrt(2 * self.K / mass)))
        for column in (2, 3):
            whirl = c.whirl[-1, column]
            assert np.all(c.whirl[:, column] == whirl)
            self.assert_close(c.frequency[:, column], conical[whirl])
        assert conical[-1][-1] < np.sqrt(2 * self.K / mass) < conical[-1][0]  # the crossing happened

    def test_critical_speeds_are_the_analytic_1x_crossings(self):
        mass, transverse, polar, k_tilt = self.rigid_body()
        cs = modal.critical_speeds(self.model(), 50.0)
        cylindrical = np.sqrt(2 * self.K / mass)
        self.assert_close(cs.forward, np.array([cylindrical, np.sqrt(k_tilt / (transverse - polar))]))
        self.assert_close(cs.backward, np.array([cylindrical, np.sqrt(k_tilt / (transverse + polar))]))
        np.testing.assert_array_less(np.abs(cs.damping_ratio), self.tolerance(cs.speed))  # undamped: rounding


def test_paper_rotor_campbell_tracks_forward_up_and_backward_down():
    c = modal.campbell(paper(), np.linspace(0.0, 3000.0, 61), 8)
    rising = c.frequency[-1] > c.frequency[0]
    assert rising.sum() == 4
    assert np.all(c.whirl[:, rising] == 1) and np.all(c.whirl[:, ~rising] == -1)
    assert np.all(np.diff(c.frequency[:, rising], axis=0) > 0)
    assert np.all(np.diff(c.frequency[:, ~rising], axis=0) < 0)
    np.testing.assert_allclose(c.log_decrement, 2 * np.pi * c.damping_ratio / np.sqrt(1 - c.damping_ratio**2))
    assert np.all((c.damping_ratio > 0) & (c.damping_ratio < 0.05))


def test_paper_rotor_critical_speeds_come_in_forward_backward_sets():
    model = paper()
    cs = modal.critical_speeds(model, 3000.0)
    assert cs.forward.size == cs.backward.size == 4
    assert np.all(cs.backward < cs.forward)
    np.testing.assert_allclose(cs.rest_frequency[::2], cs.rest_frequency[1::2])
    np.testing.assert_allclose(cs.rest_frequency[::2], TABLE3, rtol=2e-3)
    here = modal.campbell(model, cs.speed, 8)  # re-solved at the roots: omega_d = Omega
    residual = np.min(np.abs(here.frequency - cs.speed[:, None]), axis=1) / cs.speed
    assert np.all(residual < 1e-8), residual


def test_campbell_rejects_more_modes_than_exist():
    with pytest.raises(ValueError, match="oscillating modes"):
        modal.campbell(rotor(elements=2, k=1e5), [0.0], 100)
