"""Energy conservation of the free rotor and the energy ledger in time, and the check that catches a missing term.

docs/verification.md lists what each test checks, its truth, tolerance and measured numbers."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from checks import conservation_drift, ledger_error
from rotors import free_rotor
from rotorsweep.analysis.dynamics import reduce
from rotorsweep.analysis.reduction import modal_basis
from rotorsweep.rotor.case import case_from_dict
from rotorsweep.rotor.model import build_model

# --- energy conservation and the energy ledger in time ------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("order", [2, 4])
@pytest.mark.parametrize(
    "method, elements, run",
    [("modal", 4, {"rtol": 1e-11, "atol": 1e-13}), ("full", 2, {"rtol": 1e-7, "atol": 1e-10})],
    ids=["modal", "full"],
)
def test_free_rotor_conserves_energy(simulate, order, method, elements, run):
    """No damping, torque or load: max |T + U - E0| over 1 s below 1e-6 of E0 *and* of the vibration energy.

    E0 (~560 J) is almost all spin energy, so the second, 3e6 times stricter scale is the one that
    tests the lateral dynamics: the largest strain + spring energy max U (~1e-4 J).
    """
    res = simulate(free_rotor(order, elements, method, **run))
    assert res.summary.outcome in ("passed", "incomplete")
    energy = res.energy["kinetic"] + res.energy["potential"]
    drift = np.max(np.abs(energy - energy[0]))
    vibration = np.max(res.energy["potential"])
    print(f"measured: free rotor {method} order {order}: drift/E0 {drift / energy[0]:.1e}, "
          f"drift/maxU {drift / vibration:.1e} (maxU {vibration:.2e} J, E0 {energy[0]:.1f} J)")
    assert res.t[-1] == pytest.approx(1.0)
    spin_inertia = build_model(case_from_dict(free_rotor(order, elements, method))).polar_inertia
    exchanged = spin_inertia * 300.0 * np.ptp(res.speed)
    assert exchanged > 0.1 * vibration  # the free spin does trade energy with the vibration
    assert drift < 1e-6 * energy[0]
    assert drift < 1e-6 * vibration


@pytest.mark.parametrize(
    "drive",
    [
        {"kind": "torque", "torque": 0.2, "initial_speed": 100.0, "load_torque": 0.05},
        {"kind": "speed", "initial_speed": 100.0, "acceleration": 80.0, "load_torque": 0.05},
        {"kind": "motor", "stall_torque": 0.4, "no_load_speed": 400.0, "initial_speed": 100.0, "load_torque": 0.05},
    ],
    ids=["torque", "speed", "motor"],
)
def test_energy_ledger_closes_with_damping_drive_and_load(simulate, flexible, drive):
    """drive work - load work - dissipated = Delta(T + U) at every sample, within 1e-6 of the drive work.

    Also within 1e-4 of the dissipated energy alone, the smallest term of the balance (dampers and
    cross-coupled stiffness, whose work is in ``dissipated``).
    """
    case = flexible(order=4, damping=20.0, kxy=2e3, drive=drive, run={"duration": 1.0, "rtol": 1e-10, "atol": 1e-12})
    res = simulate(case)
    e = res.energy
    error = ledger_error(e)
    print(f"measured: ledger {drive['kind']}: error/drive {error / np.max(np.abs(e['drive_work'])):.1e}, "
          f"error/dissipated {error / e['dissipated'][-1]:.1e}")
    assert error < 1e-6 * np.max(np.abs(e["drive_work"]))
    assert e["dissipated"][-1] > 0  # (not monotone: the circulatory stiffness can feed energy in)
    assert error < 1e-4 * e["dissipated"][-1]
    assert e["load_work"][-1] == pytest.approx(0.05 * (res.angle[-1] - res.angle[0]), rel=1e-6)




@pytest.mark.parametrize("order, term", [(2, "polar"), (4, "axial")])
def test_energy_check_detects_a_term_missing_from_the_energy(order, term):
    """Mutation: scale J_p (order 2) or EA (order 4) by 1.1 in the equations of motion only.

    The deflected rotor (1 mm) conserves T + U to ~1e-10 of max U; the mutated one drifts by
    orders of magnitude more, so the conservation test can fail.
    """
    model = build_model(case_from_dict(free_rotor(order, 4, "modal")))
    dyn = reduce(model, modal_basis(model, 3000.0))
    mutated = dataclasses.replace(dyn, **{term: 1.1 * getattr(dyn, term)})
    good, bad = conservation_drift(dyn, dyn), conservation_drift(dyn, mutated)
    print(f"measured: energy mutation {term}: consistent {good:.1e}, mutated {bad:.1e}")
    assert good < 1e-8
    assert bad > 1e3 * good and bad > 1e-6
