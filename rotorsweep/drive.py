"""Drive laws: what turns the shaft (paper eq 22, ``W = T_a psi``, generalised).

A *torque* law gives the applied torque ``T(t, omega)`` and leaves the spin free, so lateral
vibration can hold it back (Sommerfeld effect).  A *prescribed-speed* law fixes
``omega(t)``; the torque that keeps it on that law is then an output.  Adding a drive is one
new class with ``prescribed``, ``torque`` or ``acceleration`` and ``nominal_speed``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .case import Case


class DriveLaw(Protocol):
    prescribed: bool

    def nominal_speed(self, t: np.ndarray, spin_inertia: float, load_torque: float) -> np.ndarray:
        """Spin speed (rad/s) of the rigid rotor without vibration: the reference of every verdict."""


@dataclass(frozen=True)
class ConstantTorque:
    """Constant applied torque ``torque`` (N m) from ``initial_speed`` (rad/s)."""

    torque_value: float
    initial_speed: float
    prescribed: bool = False

    def torque(self, t: float, speed: float) -> float:
        return self.torque_value

    def nominal_speed(self, t, spin_inertia, load_torque):
        return np.maximum(self.initial_speed + (self.torque_value - load_torque) / spin_inertia * np.asarray(t), 0.0)


@dataclass(frozen=True)
class Motor:
    """Linear motor characteristic ``T = stall_torque (1 - omega / no_load_speed)``."""

    stall_torque: float
    no_load_speed: float
    initial_speed: float
    prescribed: bool = False

    def torque(self, t: float, speed: float) -> float:
        return self.stall_torque * (1.0 - speed / self.no_load_speed)

    def nominal_speed(self, t, spin_inertia, load_torque):
        """``J w' = T(w) - T_L``: exponential approach to ``w_inf = w_0 (1 - T_L / T_s)``."""
        w_inf = self.no_load_speed * (1.0 - load_torque / self.stall_torque)
        rate = self.stall_torque / (spin_inertia * self.no_load_speed)
        return w_inf + (self.initial_speed - w_inf) * np.exp(-rate * np.asarray(t))


@dataclass(frozen=True)
class PrescribedSpeed:
    """Prescribed ``omega(t) = initial_speed + acceleration t`` (rad/s); psi is not an unknown."""

    initial_speed: float
    acceleration_value: float
    prescribed: bool = True

    def acceleration(self, t: float) -> float:
        return self.acceleration_value

    def nominal_speed(self, t, spin_inertia, load_torque):
        return self.initial_speed + self.acceleration_value * np.asarray(t)


@dataclass(frozen=True)
class SpinLoad:
    """Load torque (N m) against the spin: Coulomb ``coulomb`` (N m), held at rest up to that value.

    While the spin moves in ``direction`` (+1 forward, -1 backward) the load is
    ``coulomb * direction``; at rest it is whatever holds the spin, up to ``coulomb`` (stick).
    """

    coulomb: float = 0.0

    @property
    def sticks(self) -> bool:
        """Whether the load can hold the spin at rest (it has a Coulomb part)."""
        return self.coulomb > 0.0

    def torque(self, speed: float, direction: int) -> float:
        """Load torque (N m) at ``speed`` (rad/s) while moving in ``direction``."""
        return self.coulomb * direction

    def constant(self, direction: int) -> float | None:
        """The load torque if it does not depend on the speed (then it is bound once), else None."""
        return self.coulomb * direction


def load_from_case(case: Case) -> SpinLoad:
    """The case's load torque laws."""
    return SpinLoad(coulomb=case.drive.load_torque)


def drive_from_case(case: Case, spin_inertia: float) -> ConstantTorque | Motor | PrescribedSpeed:
    """The case's drive law; ``acceleration`` of a torque drive means ``torque = acceleration x J_P``."""
    d = case.drive
    if d.kind == "speed":
        return PrescribedSpeed(d.initial_speed, d.acceleration or 0.0)
    if d.kind == "motor":
        return Motor(d.stall_torque, d.no_load_speed, d.initial_speed)
    case.require_drive()
    torque = d.torque if d.torque is not None else d.acceleration * spin_inertia
    return ConstantTorque(torque, d.initial_speed)

