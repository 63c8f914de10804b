"""The modal reduction with residual flexibility: right between the peaks and at the bearings.

Truths: the full finite-element frequency response ``Z(W)^-1 F`` (an independent linear solve
of every DOF), the static residual flexibility written from the dropped modes' eigenpairs
``sum_dropped phi phi' F / w^2``, and the bearing force ``-(K_b + i W C_b) X_b`` of the
harmonic orbit."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from rotors import PAPER_CASE
from rotorsweep.analysis.harmonic import (
    orbit_axes,
    steady_response,
    tracked_1x,
    translation_axes,
    unbalance_vector,
    unit_response,
)
from rotorsweep.analysis.reduction import complete_basis, completeness_error, undamped_modes
from rotorsweep.rotor.case import case_from_dict, load_case
from rotorsweep.rotor.model import build_model
from rotorsweep.simulation.plan import choose_formulation

PAPER_SPEEDS = np.linspace(20.0, 1500.0, 149)  # not on the residual table's speeds


@pytest.fixture(scope="module")
def paper():
    case = load_case(PAPER_CASE)
    model = build_model(case)
    return case, model, choose_formulation(case, model, (0.0, 1475.8))


def test_the_paper_basis_plus_correction_is_the_full_response_between_the_peaks(paper):
    """Every node's 1X orbit within 0.1 % of the largest at 149 speeds up to 1500 rad/s (target 1 %).

    Without the correction, or with its static part only, the same basis misses by more than 1 %:
    the test sees the correction.
    """
    case, model, formulation = paper
    basis = formulation.dynamics.basis
    error = completeness_error(model, basis, formulation.residual, PAPER_SPEEDS)
    full = unit_response(model, PAPER_SPEEDS)
    kept = unit_response(model, PAPER_SPEEDS, basis)
    scale = translation_axes(full).max(axis=-1)
    uncorrected = translation_axes(kept - full).max(axis=-1) / scale
    static_only = translation_axes(kept + formulation.residual.table[0] - full).max(axis=-1) / scale
    print(f"measured: paper basis ({basis.shape[1]} modes): corrected {error.max():.1e}, "
          f"static correction {static_only.max():.1e}, uncorrected {uncorrected.max():.1e}")
    assert basis.shape[1] == 6
    assert error.max() < 1e-3
    assert formulation.completeness < 1e-3
    assert uncorrected.max() > 1e-2 and static_only.max() > 1e-2


def test_the_static_residual_is_the_dropped_modes_flexibility(paper):
    """``D(0) = sum over the dropped modes of phi phi' F / w^2`` (mass-normalised eigenpairs)."""
    _, model, formulation = paper
    frequencies, vectors = undamped_modes(model)
    dropped = vectors[:, formulation.dynamics.size :]
    expected = dropped @ ((dropped.T @ unbalance_vector(model)) / frequencies[formulation.dynamics.size :] ** 2)
    np.testing.assert_allclose(formulation.residual.table[0], expected, rtol=0, atol=1e-9 * np.abs(expected).max())


def test_completeness_keeps_the_modes_a_run_sweeps_over(paper):
    """A cutoff below the first bending mode (1049 rad/s) with a run to 1500 rad/s: the check keeps it."""
    _, model, _ = paper
    reduced = complete_basis(model, cutoff=500.0, low=0.0, high=1500.0, tolerance=0.01)
    frequencies = undamped_modes(model)[0]
    assert np.sum(frequencies <= 500.0) == 4
    assert reduced.basis.shape[1] >= 6 and reduced.completeness <= 0.01
    loose = complete_basis(model, cutoff=500.0, low=0.0, high=1500.0, tolerance=1.0)
    assert loose.basis.shape[1] == 4 and loose.completeness > 0.01


@pytest.mark.parametrize("kyy", [1e5, 1.5e5], ids=["isotropic", "anisotropic"])
def test_constant_speed_run_between_the_peaks_is_the_full_response_at_every_node_and_bearing(
    simulate, flexible, kyy
):
    """650 rad/s prescribed (between the 2nd and 3rd critical) on the 4-element rotor, cutoff 1.2 x 650 rad/s.

    Every node's fitted 1X orbit within 0.5 % of the largest of the full FE harmonic response, and
    each bearing's 1X force within 0.5 % of the largest of ``-(K_b + i W C_b) X_b``.  The kept modes
    alone (with the dampers' attachment modes, which the resistance check adds here) miss by 0.5 % at
    this speed, 200 times the corrected error.
    """
    speed = 650.0
    case = flexible(elements=4, damping=200.0, kyy=kyy, angle=0.5, disk=False,
                    drive={"kind": "speed", "initial_speed": speed},
                    run={"duration": 0.4, "output_rate": 20 * speed / (2 * np.pi), "rtol": 1e-9, "atol": 1e-12,
                         "cutoff_ratio": 1.2, "completeness_tolerance": 0.01})
    res = simulate(case)
    model = build_model(case_from_dict(case))
    reference = steady_response(model, [speed])[0]
    with h5py.File(res.path) as f:
        fx, fy = f["bearing/force_x"][()], f["bearing/force_y"][()]
    at = res.t[-1] - 4 * 2 * np.pi / speed
    fitted_u, fitted_v = (tracked_1x(res.t, res.angle, x, at, revolutions=3) for x in (res.u, res.v))
    ref_u, ref_v = reference[0::4], reference[1::4]
    scale = orbit_axes(ref_u, ref_v)[0].max()
    orbit_error = orbit_axes(fitted_u - ref_u, fitted_v - ref_v)[0].max() / scale
    b = model.bearings
    xb = np.stack([reference[4 * b.node], reference[4 * b.node + 1]], axis=1)  # (bearing, 2)
    ref_force = -np.einsum("bij,bj->bi", b.stiffness + 1j * speed * b.damping, xb)
    fitted_fx, fitted_fy = (tracked_1x(res.t, res.angle, x, at, revolutions=3) for x in (fx, fy))
    force_scale = orbit_axes(ref_force[:, 0], ref_force[:, 1])[0].max()
    force_error = orbit_axes(fitted_fx - ref_force[:, 0], fitted_fy - ref_force[:, 1])[0].max() / force_scale
    basis = choose_formulation(case_from_dict(case), model, (speed, speed)).dynamics.basis
    kept_only = steady_response(model, [speed], basis)[0]
    kept_error = orbit_axes(kept_only[0::4] - ref_u, kept_only[1::4] - ref_v)[0].max() / scale
    print(f"measured: 650 rad/s kyy={kyy:g}, {int(res.attrs['modes_kept'])} modes: orbit error {orbit_error:.1e}, "
          f"bearing force error {force_error:.1e}, kept modes alone {kept_error:.1e}")
    assert orbit_error < 5e-3 and force_error < 5e-3
    assert kept_error > 1e-3 and kept_error > 20 * orbit_error
