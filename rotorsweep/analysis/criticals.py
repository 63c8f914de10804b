"""The critical speeds a verdict judges: every resonance that the unbalance excites, whatever its whirl.

A rotating unbalance is a forward 1X force.  On isotropic supports it excites only the forward
modes, and the backward 1X crossings of the Campbell diagram are no resonances.  On anisotropic
supports (every fluid-film bearing, most pedestals) the modes are elliptical or planar, and the
unbalance excites the crossings labelled backward or planar too: a non-ideal drive can be captured
at any of them (the multi-Sommerfeld effect; Bharti et al., J. Sound Vib. 442 (2019) 330-349).
API 684 defines a critical speed by the peak of the unbalance response, whatever the whirl sense.

The rules (docs/results.md, "Critical speeds judged"):

* **Excited.** A crossing is a critical speed when a forward 1X force excites its mode: its
  :func:`~rotorsweep.analysis.modal.forward_content` is at least ``EXCITED_CONTENT``.  On isotropic
  supports a backward mode's content is rounding (1e-13 on the paper rotor), a forward mode's 1.
  Where along the shaft the unbalance sits is left out: a study moves it, and a mode with a node at
  the unbalance is then passed with a small peak, not dropped from the list.
* **A lightly damped, isolated crossing is its own critical speed.** With ``zeta < LIGHT_DAMPING``
  and no other excited crossing within the sum of their half-widths ``zeta omega``, the peak of the
  response lies within ``zeta^2`` (0.25 %) of the crossing, far inside the verdict's band, and the
  crossing (converged to 1e-10) is the critical speed.
* **Otherwise the peaks of the response decide.** Excited crossings closer than the sum of their
  half-widths (a near-isotropic pair; the heavily damped modes of a fluid-film bearing, whose
  half-widths overlap) form a cluster, whose region reaches to the geometric means with its
  neighbours.  Its critical speeds are the peaks, in that region, of the largest radial amplitude
  over the nodes of the linear 1X unbalance response (API 684), searched on a grid refined within
  ``+-3 zeta omega`` of every crossing and then refined (``response.refine_maximum``).  Each peak
  belongs to one of the cluster's crossings, and carries its whirl: the assignment with the largest
  sum of ``c / (1 + d^2)``, ``c`` the crossing's forward content and ``d`` its detuning from the peak
  in half-widths (a mode's share of the response at the peak, as a single mode's resonance curve
  gives it).  The crossing is kept beside the critical speed.  A cluster whose response has no peak
  (no unbalance, or one at a node of its modes) is one critical speed, at its most excited crossing.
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
"""Damping ratio (1) below which an isolated crossing is its own critical speed (its peak is within zeta^2)."""

PEAK_GRID = 200
"""Equal steps of the grid on which a cluster's peaks are searched (refined near each of its crossings)."""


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


def _clusters(speed: np.ndarray, half_width: np.ndarray) -> list[np.ndarray]:
    """Indices of the crossings (ascending ``speed``) whose half-widths overlap a neighbour's, chained."""
    if not speed.size:
        return []
    apart = np.diff(speed) >= half_width[:-1] + half_width[1:]
    return np.split(np.arange(speed.size), np.flatnonzero(apart) + 1)


def _cluster_peaks(largest, crossing: np.ndarray, zeta: np.ndarray, content: np.ndarray, low: float,
                   high: float) -> dict[int, float]:
    """The critical speeds (rad/s) of one cluster of crossings, by the index of the crossing each belongs to."""
    grid = speed_grid(np.linspace(low, high, PEAK_GRID + 1), crossing, zeta)
    grid = grid[(grid >= low) & (grid <= high)]
    value = largest(grid[None, :])[0]
    interior = np.flatnonzero((value[1:-1] > value[:-2]) & (value[1:-1] >= value[2:])) + 1
    if not interior.size:
        return {int(np.argmax(content)): float(crossing[np.argmax(content)])}
    peaks = refine_maximum(largest, grid[interior - 1], grid[interior], grid[interior + 1])[0]
    distance = np.abs(peaks[:, None] - crossing) / (zeta * crossing)
    rows, members = linear_sum_assignment(content / (1.0 + distance**2), maximize=True)
    return dict(zip(members.tolist(), peaks[rows].tolist()))


def judged_criticals(model: RotorModel, found: CriticalSpeeds, basis: np.ndarray | None = None) -> JudgedCriticals:
    """The resonances of ``found`` (the model's 1X crossings) that the unbalance excites, by the rules above.

    ``basis`` (mass-normalised modes, as the crossings were found on) makes the response a Galerkin
    one of its size.
    """
    excited = np.flatnonzero(found.excited)
    crossing, zeta = found.speed[excited], found.damping_ratio[excited]
    content = found.forward_content[excited]
    clusters = _clusters(crossing, zeta * crossing)
    chosen: dict[int, float] = {}
    largest = None
    for k, cluster in enumerate(clusters):
        if cluster.size == 1 and zeta[cluster[0]] < LIGHT_DAMPING:
            chosen[int(cluster[0])] = float(crossing[cluster[0]])
            continue
        largest = largest or _largest_amplitude(model, basis)
        low = np.sqrt(crossing[clusters[k - 1][-1]] * crossing[cluster[0]]) if k else 0.5 * crossing[cluster[0]]
        high = (np.sqrt(crossing[cluster[-1]] * crossing[clusters[k + 1][0]]) if k + 1 < len(clusters)
                else crossing[cluster[-1]] * (1.0 + 3.0 * zeta[cluster].max()))
        found_here = _cluster_peaks(largest, crossing[cluster], zeta[cluster], content[cluster], low, high)
        chosen.update({int(cluster[m]): speed for m, speed in found_here.items()})
    members = np.array(sorted(chosen, key=chosen.get), dtype=int)
    index = excited[members]
    return JudgedCriticals(
        speed=np.array([chosen[k] for k in members], dtype=float),
        crossing=found.speed[index],
        whirl=found.whirl[index],
        damping_ratio=found.damping_ratio[index],
        forward_content=found.forward_content[index],
    )
