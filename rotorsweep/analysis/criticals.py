"""The critical speeds a verdict judges: every resonance that the unbalance excites, whatever its whirl.

A rotating unbalance is a forward 1X force.  On isotropic supports it excites only the forward
modes, and the backward 1X crossings of the Campbell diagram are no resonances.  On anisotropic
supports (every fluid-film bearing, most pedestals) the modes are elliptical or planar, and the
unbalance excites the crossings labelled backward or planar too: a non-ideal drive can be captured
at any of them (the multi-Sommerfeld effect; Bharti et al., J. Sound Vib. 442 (2019) 330-349).
API 684 defines a critical speed by the peak of the unbalance response, whatever the whirl sense.

The rules (docs/results.md, "critical speeds judged"):

* **Excited.** A crossing is a critical speed when the forward 1X force excites its mode: its
  :func:`~rotorsweep.analysis.modal.forward_content` is at least ``EXCITED_CONTENT``.  On isotropic
  supports a backward mode's content is rounding (1e-13 on the paper rotor), a forward mode's 1; a
  mode that the forward force excites by less than 1e-3 of its energy has a resistive-torque peak
  below 1e-3 of a forward mode's with the same damping.
* **Peaks.** The resonances are the peaks of the largest radial amplitude over the nodes of the
  linear 1X unbalance response, searched on a grid refined within ``+-3 zeta omega`` of every excited
  crossing and then refined (``response.refine_maximum``).  Each peak belongs to the excited crossing
  that contributes most to it, one crossing per peak, and carries that crossing's whirl: the
  assignment of peaks to crossings with the largest sum of ``c / (1 + d^2)``, with
  ``c`` the crossing's forward content and ``d = |W_peak - omega| / (zeta omega)`` its detuning in
  half-widths (a mode's share of the response energy at the peak, as a single mode's resonance curve
  gives it).
  Crossings closer than their half-widths make one peak (a near-isotropic pair, the heavily damped
  modes of a fluid-film bearing): they are one critical speed, and a crossing with no peak of its
  own is no critical speed.
* **Speed.** The critical speed reported and judged is the peak's (API 684), with the crossing kept
  beside it; for a lightly damped crossing (``zeta < LIGHT_DAMPING``) whose peak lies within a
  half-width of it, the peak is within ``zeta^2`` (0.25 %) of the crossing, far inside the verdict's
  band, and the crossing (converged to 1e-10) is the critical speed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..rotor.fem import DOFS_PER_NODE, U, V, dof
from ..rotor.model import RotorModel
from .harmonic import orbit_axes, response_function
from .modal import CriticalSpeeds
from .response import refine_maximum, speed_grid
from .verdict import WHIRL_NAMES

LIGHT_DAMPING = 0.05
"""Damping ratio (1) below which a single crossing is its own critical speed (its peak is within zeta^2)."""

PEAK_GRID = 200
"""Equal steps of the coarse grid on which the peaks are searched (refined near every excited crossing)."""

@dataclass(frozen=True)
class JudgedCriticals:
    """The critical speeds a verdict judges, ascending: ``speed`` (rad/s) of each resonance, the 1X
    ``crossing`` (rad/s) of its mode, its ``whirl`` (+1 forward, -1 backward, 0 planar), ``damping_ratio``
    (1) and ``forward_content`` (1) at the crossing."""

    speed: np.ndarray
    crossing: np.ndarray
    whirl: np.ndarray
    damping_ratio: np.ndarray
    forward_content: np.ndarray

    @property
    def whirl_names(self) -> list[str]:
        return [WHIRL_NAMES[int(w)] for w in self.whirl]


def _largest_amplitude(model: RotorModel, basis: np.ndarray | None):
    """``f(W)``: the largest major semi-axis (m) over the nodes of the 1X unbalance response at speeds ``W``."""
    response = response_function(model, basis)
    nodes = np.arange(model.n_dofs // DOFS_PER_NODE)

    def largest(speeds: np.ndarray) -> np.ndarray:
        x = response(np.ravel(speeds))
        return orbit_axes(x[:, dof(nodes, U)], x[:, dof(nodes, V)])[0].max(axis=1).reshape(np.shape(speeds))

    return largest


def judged_criticals(model: RotorModel, found: CriticalSpeeds, basis: np.ndarray | None = None) -> JudgedCriticals:
    """The resonances of ``found`` (the model's 1X crossings) that the unbalance excites, by the rules above.

    ``basis`` (mass-normalised modes, as the crossings were found on) makes the response a Galerkin
    one of its size.
    """
    excited = np.flatnonzero(found.excited)
    crossing, zeta = found.speed[excited], found.damping_ratio[excited]
    if not excited.size:
        return JudgedCriticals(*(np.zeros(0) for _ in range(2)), np.zeros(0, dtype=int), np.zeros(0), np.zeros(0))
    top = float(np.max(crossing * (1.0 + 3.0 * zeta)))
    grid = speed_grid(np.linspace(0.0, top, PEAK_GRID + 1)[1:], crossing, zeta)
    largest = _largest_amplitude(model, basis)
    amplitude = largest(grid[None, :])[0]
    interior = np.flatnonzero((amplitude[1:-1] > amplitude[:-2]) & (amplitude[1:-1] >= amplitude[2:])) + 1
    peaks = refine_maximum(largest, grid[interior - 1], grid[interior], grid[interior + 1])[0] if interior.size else []
    peaks = np.asarray(peaks, dtype=float)
    distance = np.abs(peaks[:, None] - crossing) / (zeta * crossing)
    rows, members = linear_sum_assignment(found.forward_content[excited] / (1.0 + distance**2), maximize=True)
    light = (zeta[members] < LIGHT_DAMPING) & (distance[rows, members] <= 1.0)
    chosen = dict(zip(members.tolist(), np.where(light, crossing[members], peaks[rows]).tolist()))
    members = np.array(sorted(chosen, key=chosen.get), dtype=int)
    index = excited[members]
    return JudgedCriticals(
        speed=np.array([chosen[k] for k in members], dtype=float),
        crossing=found.speed[index],
        whirl=found.whirl[index],
        damping_ratio=found.damping_ratio[index],
        forward_content=found.forward_content[index],
    )
