"""Every drive kind meets the protocol its flags name."""

from __future__ import annotations

import pytest

from rotorsweep.rotor.case import case_from_dict


@pytest.mark.parametrize("drive", [
    {"kind": "torque", "torque": 0.3},
    {"kind": "torque", "torque": 0.3, "ramp_time": 0.2},
    {"kind": "speed", "acceleration": 100.0},
    {"kind": "motor", "stall_torque": 0.3, "no_load_speed": 400.0},
    {"kind": "induction", "synchronous_speed": 400.0, "breakdown_torque": 0.3, "breakdown_slip": 0.3},
    {"kind": "curve", "speeds": [0.0, 200.0, 400.0], "torques": [0.3, 0.25, 0.0]},
    {"kind": "controlled", "acceleration": 400.0, "target_speed": 300.0, "torque_limit": 0.5},
], ids=lambda d: d["kind"] + ("-ramp" if "ramp_time" in d else ""))
def test_every_drive_kind_meets_the_protocol_its_flags_name(jeffcott, drive):
    """``prescribed`` and ``states`` pick the protocol the run calls; the law has what that protocol declares."""
    from rotorsweep.rotor.drive import ControlledLaw, DriveLaw, PrescribedLaw, TorqueLaw, drive_from_case

    law = drive_from_case(case_from_dict(jeffcott().case(drive)), 0.01)
    assert isinstance(law, DriveLaw)
    expected = PrescribedLaw if law.prescribed else ControlledLaw if law.states else TorqueLaw
    assert isinstance(law, expected)
    assert all(isinstance(b, float) and b > 0 for b in law.breaks)
