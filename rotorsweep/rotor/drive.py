"""Drive laws and load torques: what turns the shaft and what holds it back (paper eq 22, generalised).

A *torque* law gives the applied torque ``T(t, omega)`` (N m) and leaves the spin free, so lateral
vibration can hold it back (Sommerfeld effect).  A *prescribed-speed* law fixes ``omega(t)``; the
torque that keeps it there is an output.  A *controlled* law is a speed controller with a torque
limit: it carries one state of its own (the integral of the speed error).  A new drive kind is
one new class that meets one of the protocols :class:`TorqueLaw`, :class:`PrescribedLaw` or
:class:`ControlledLaw`, and one line in :func:`drive_from_case`.
docs/model.md, sect. 7, states every law.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from .case import Case


@runtime_checkable
class DriveLaw(Protocol):
    """What every drive law has; :class:`rotorsweep.analysis.transient.RunupProblem` reads these first.

    ``prescribed`` and ``states`` say which of the three kinds below the law is, and so which
    method the run calls: :class:`TorqueLaw`, :class:`PrescribedLaw` or :class:`ControlledLaw`.
    """

    prescribed: bool  # True: the law prescribes the spin (PrescribedLaw)
    initial_speed: float  # rad/s
    states: int  # extra states of the drive in the integrated vector: 0, or 1 for a ControlledLaw
    breaks: tuple[float, ...]  # times (s) where the law changes form: the integration stops there


@runtime_checkable
class TorqueLaw(DriveLaw, Protocol):
    """A free-spin drive without states of its own (``prescribed`` False, ``states`` 0)."""

    def torque(self, t: float, speed: float) -> float:
        """Drive torque (N m) at time ``t`` (s) and spin speed ``speed`` (rad/s)."""


@runtime_checkable
class PrescribedLaw(DriveLaw, Protocol):
    """A prescribed spin (``prescribed`` True): the drive torque is the reaction, an output."""

    def acceleration(self, t: float) -> float:
        """Spin acceleration (rad/s^2) at time ``t`` (s)."""


@runtime_checkable
class ControlledLaw(DriveLaw, Protocol):
    """A free-spin drive with ``states`` states of its own (a speed controller), limited to ``torque_limit``."""

    torque_limit: float  # N m

    def command(self, t: float, speed: float, state: float) -> tuple[float, float, float]:
        """Applied torque (N m), the rate of the state and the commanded (unclipped) torque (N m)."""


@dataclass(frozen=True)
class ConstantTorque:
    """Constant applied torque ``torque_value`` (N m) from ``initial_speed`` (rad/s)."""

    torque_value: float
    initial_speed: float
    prescribed: bool = False
    states: int = 0
    breaks: tuple[float, ...] = ()

    def torque(self, t: float, speed: float) -> float:
        return self.torque_value


@dataclass(frozen=True)
class Motor:
    """Linear motor characteristic ``T = stall_torque (1 - omega / no_load_speed)`` (N m)."""

    stall_torque: float
    no_load_speed: float
    initial_speed: float
    prescribed: bool = False
    states: int = 0
    breaks: tuple[float, ...] = ()

    def torque(self, t: float, speed: float) -> float:
        return self.stall_torque * (1.0 - speed / self.no_load_speed)


@dataclass(frozen=True)
class InductionMotor:
    """Kloss curve ``T = 2 T_b / (s / s_b + s_b / s)`` with slip ``s = 1 - omega / omega_s``.

    ``synchronous_speed`` ``omega_s`` (rad/s), ``breakdown_torque`` ``T_b`` (N m) at the breakdown
    slip ``breakdown_slip`` ``s_b`` (1).  Written as ``2 T_b s s_b / (s^2 + s_b^2)``, it is 0 at
    synchronous speed and negative above it (the generator branch brakes the rotor).

    >>> InductionMotor(100.0, 2.0, 0.2, 0.0).torque(0.0, 80.0)  # at the breakdown slip
    2.0
    """

    synchronous_speed: float
    breakdown_torque: float
    breakdown_slip: float
    initial_speed: float
    prescribed: bool = False
    states: int = 0
    breaks: tuple[float, ...] = ()

    def torque(self, t: float, speed: float) -> float:
        s, sb = 1.0 - speed / self.synchronous_speed, self.breakdown_slip
        return 2.0 * self.breakdown_torque * s * sb / (s * s + sb * sb)


@dataclass(frozen=True)
class TorqueCurve:
    """Tabulated torque-speed curve: ``torques`` (N m) at ``speeds`` (rad/s, from 0, increasing).

    Between the points, monotone piecewise-cubic (PCHIP) interpolation: no overshoot between
    points, monotone where the data are.  Beyond the last point the last segment's slope
    (its secant) continues linearly; below 0 rad/s the torque at rest holds.
    """

    speeds: tuple[float, ...]
    torques: tuple[float, ...]
    initial_speed: float
    prescribed: bool = False
    states: int = 0
    breaks: tuple[float, ...] = ()
    _breaks: list = field(init=False, repr=False, compare=False)
    _coefficients: list = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        from scipy.interpolate import PchipInterpolator  # slow to import: only a curve drive needs it

        pchip = PchipInterpolator(np.asarray(self.speeds), np.asarray(self.torques))
        object.__setattr__(self, "_breaks", [float(x) for x in pchip.x])
        object.__setattr__(self, "_coefficients", [tuple(map(float, c)) for c in pchip.c.T])

    def torque(self, t: float, speed: float) -> float:
        x = self._breaks
        if speed >= x[-1]:
            slope = (self.torques[-1] - self.torques[-2]) / (x[-1] - x[-2])
            return self.torques[-1] + slope * (speed - x[-1])
        if speed <= 0.0:
            return self.torques[0]
        i = min(bisect.bisect_right(x, speed), len(x) - 1) - 1  # a NaN speed (a rejected trial step) stays NaN
        a, b, c, d = self._coefficients[i]
        h = speed - x[i]
        return ((a * h + b) * h + c) * h + d


@dataclass(frozen=True)
class SoftStart:
    """A torque law scaled by ``min(1, t / ramp_time)`` (``ramp_time`` in s): a soft starter."""

    law: DriveLaw
    ramp_time: float
    prescribed: bool = False
    states: int = 0

    @property
    def initial_speed(self) -> float:
        return self.law.initial_speed

    @property
    def breaks(self) -> tuple[float, ...]:
        return (self.ramp_time, *self.law.breaks)

    def torque(self, t: float, speed: float) -> float:
        return self.law.torque(t, speed) * min(1.0, t / self.ramp_time)


@dataclass(frozen=True)
class PrescribedSpeed:
    """Prescribed ``omega(t) = initial_speed + acceleration t`` (rad/s); psi is not an unknown."""

    initial_speed: float
    acceleration_value: float
    prescribed: bool = True
    states: int = 0
    breaks: tuple[float, ...] = ()

    def acceleration(self, t: float) -> float:
        return self.acceleration_value


def _per_speed(scalar):
    """``scalar(speed)`` (N m of one float speed, rad/s) as a function of speeds of any shape."""

    def torque(speeds):
        flat = np.ravel(np.asarray(speeds, dtype=float))
        return np.array([scalar(float(w)) for w in flat]).reshape(np.shape(speeds))

    return torque


def steady_torque(law: DriveLaw, t: float):
    """The torque (N m) the free-spin drive ``law`` holds at time ``t`` (s), as a function of speeds (rad/s).

    A torque law's own curve at ``t``; a speed controller can give up to its torque limit at any
    speed.  Not defined for a prescribed speed.
    """
    if law.prescribed:
        raise ValueError("a prescribed speed has no torque curve")
    if law.states:
        return lambda speeds: np.full(np.shape(speeds), law.torque_limit)
    return _per_speed(lambda speed: law.torque(t, speed))


def load_curve(load: SpinLoad):
    """The load torque (N m) of a forward spin as a function of speeds (rad/s)."""
    return _per_speed(lambda speed: load.torque(speed, 1))


CONTROLLER_DAMPING = 1.0  # damping ratio of the rigid rotor's closed speed loop (critically damped)
DEFAULT_BANDWIDTH = 20.0  # rad/s, the speed loop's natural frequency unless drive.speed_bandwidth is given


@dataclass(frozen=True)
class ControlledSpeed:
    """A speed-controlled drive (variable-frequency drive): PI control with feed-forward, torque limit.

    The reference ramps at ``acceleration`` (rad/s^2) from ``initial_speed`` to ``target_speed``
    (rad/s) and holds.  With the speed error ``e = omega_ref - omega`` and its integral ``z`` (the
    drive's state, rad), the commanded torque is

        T_cmd = J (omega_ref_d + 2 zeta w_b e + w_b^2 z),

    so the rigid rotor of spin inertia ``J`` (kg m^2) follows the reference exactly, and a disturbance
    torque is rejected by a critically damped (``zeta = 1``) loop of natural frequency ``w_b``
    (``bandwidth``, rad/s).  The applied torque is ``T_cmd`` clipped to ``+-torque_limit`` (N m); while
    clipped, the integral stops where it would wind up further (conditional integration).
    """

    initial_speed: float
    acceleration_value: float
    target_speed: float
    torque_limit: float
    inertia: float
    bandwidth: float = DEFAULT_BANDWIDTH
    prescribed: bool = False
    states: int = 1

    @property
    def breaks(self) -> tuple[float, ...]:
        """The end of the ramp."""
        return (abs(self.target_speed - self.initial_speed) / self.acceleration_value,)

    def reference(self, t: float) -> tuple[float, float]:
        """Reference speed (rad/s) and its rate (rad/s^2) at ``t`` (s)."""
        rising = self.target_speed >= self.initial_speed
        rate = self.acceleration_value if rising else -self.acceleration_value
        speed = self.initial_speed + rate * t
        if (speed >= self.target_speed) == rising:
            return self.target_speed, 0.0
        return speed, rate

    def command(self, t: float, speed: float, integral: float) -> tuple[float, float, float]:
        """Applied torque (N m), the rate of the integral state (rad/s) and the commanded torque (N m)."""
        reference, rate = self.reference(t)
        error = reference - speed
        wb = self.bandwidth
        commanded = self.inertia * (rate + 2.0 * CONTROLLER_DAMPING * wb * error + wb * wb * integral)
        limit = self.torque_limit
        if commanded > limit:
            return limit, (0.0 if error > 0.0 else error), commanded
        if commanded < -limit:
            return -limit, (0.0 if error < 0.0 else error), commanded
        return commanded, error, commanded



@dataclass(frozen=True)
class SpinLoad:
    """Load torque (N m) against the spin: Coulomb ``coulomb`` (N m), viscous ``viscous`` (N m s/rad)
    and quadratic ``quadratic`` (N m s^2/rad^2, a fan or a pump).

    While the spin moves in ``direction`` (+1 forward, -1 backward) the load is
    ``coulomb direction + viscous omega + quadratic omega |omega|``; at rest it is whatever holds the
    spin, up to ``coulomb`` (stick).
    """

    coulomb: float = 0.0
    viscous: float = 0.0
    quadratic: float = 0.0

    @property
    def sticks(self) -> bool:
        """Whether the load can hold the spin at rest (it has a Coulomb part)."""
        return self.coulomb > 0.0

    def torque(self, speed: float, direction: int) -> float:
        """Load torque (N m) at ``speed`` (rad/s) while moving in ``direction``."""
        return self.coulomb * direction + (self.viscous + self.quadratic * abs(speed)) * speed

    def constant(self, direction: int) -> float | None:
        """The load torque if it does not depend on the speed (then it is bound once), else None."""
        if self.viscous or self.quadratic:
            return None
        return self.coulomb * direction


def load_from_case(case: Case) -> SpinLoad:
    """The case's load torque laws."""
    d = case.drive
    return SpinLoad(coulomb=d.load_torque, viscous=d.load_viscous, quadratic=d.load_quadratic)


def drive_from_case(case: Case, spin_inertia: float) -> DriveLaw:
    """The case's drive law; ``spin_inertia`` (kg m^2) includes ``drive.inertia``.

    ``acceleration`` of a torque drive means ``torque = acceleration x J``; a controlled drive
    derives its gains from ``J``.  ``drive.trip_time`` is applied by the run, not here.
    """
    d = case.drive
    if d.kind == "speed":
        return PrescribedSpeed(d.initial_speed, d.acceleration or 0.0)
    if d.kind == "controlled":
        return ControlledSpeed(d.initial_speed, d.acceleration, d.target_speed, d.torque_limit, spin_inertia,
                               d.speed_bandwidth or DEFAULT_BANDWIDTH)
    if d.kind == "motor":
        law = Motor(d.stall_torque, d.no_load_speed, d.initial_speed)
    elif d.kind == "induction":
        law = InductionMotor(d.synchronous_speed, d.breakdown_torque, d.breakdown_slip, d.initial_speed)
    elif d.kind == "curve":
        law = TorqueCurve(d.speeds, d.torques, d.initial_speed)
    else:
        case.require_drive()
        torque = d.torque if d.torque is not None else d.acceleration * spin_inertia
        law = ConstantTorque(torque, d.initial_speed)
    return SoftStart(law, d.ramp_time) if d.ramp_time > 0 else law
