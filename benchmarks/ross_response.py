"""Compare rotorsweep's steady 1X unbalance response of the paper rotor with ROSS (run by hand, not in CI).

    python benchmarks/ross_response.py [--ross-python /opt/rossenv/venv/bin/python]

The parent (project environment) reads ``cases/paper_table2.toml``, runs ``compute_response`` (the
work of ``rotorsweep response``: 600 speeds up to 3000 rad/s refined around the critical speeds),
and passes the rotor and the very same speed grid to this file under the ROSS interpreter with
``--ross-json``.  That child builds the rotor in ROSS (Euler-Bernoulli elements as in
``benchmarks/ross_modes.py``; the 3 g unbalance mass as a ``DiskElement`` without inertia, so both
mass matrices hold it, as in ``benchmarks/ross_runup.py``), times ``run_unbalance_response`` on the
grid and prints the major semi-axis of every node's orbit (from ROSS's complex x and y amplitudes) as
JSON on its last stdout line.  The parent prints the largest differences and the peaks per critical
speed side by side.  Semi-axes do not depend on either code's phase convention.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from common import ross_child, ross_shaft_and_bearings, rotor_spec

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "cases" / "paper_table2.toml"
ROSS_PYTHON = "/opt/rossenv/venv/bin/python"
ROSS_DOFS_PER_NODE = 6  # x, y, z, alpha, beta, theta


def major_semi_axis(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Major semi-axis of the ellipse ``(Re(x e^{i t}), Re(y e^{i t}))``: |forward| + |backward| parts."""
    return 0.5 * (np.abs(x + 1j * y) + np.abs(x - 1j * y))


def ross_figures(spec: dict) -> dict:
    """Build the rotor in ROSS, time its unbalance response on ``spec['speeds']`` (runs in the ROSS venv)."""
    import ross as rs

    shaft, bearings = ross_shaft_and_bearings(rs, spec)
    disks = [rs.DiskElement(n=u["node"], m=u["mass"], Id=0.0, Ip=0.0) for u in spec["unbalances"]]
    rotor = rs.Rotor(shaft, bearing_elements=bearings, disk_elements=disks)
    speeds = np.array(spec["speeds"])
    args = (
        [u["node"] for u in spec["unbalances"]],
        [u["mass"] * u["eccentricity"] for u in spec["unbalances"]],
        [u["angle"] for u in spec["unbalances"]],
    )
    rotor.run_unbalance_response(*args, speed_range=speeds[:5])  # warm-up, not timed
    start = time.perf_counter()
    response = rotor.run_unbalance_response(*args, speed_range=speeds)
    elapsed = time.perf_counter() - start
    x = response.forced_resp[0::ROSS_DOFS_PER_NODE]  # (nodes, speeds)
    y = response.forced_resp[1::ROSS_DOFS_PER_NODE]
    return {"version": rs.__version__, "major": major_semi_axis(x, y).T.tolist(), "time": elapsed}


def rotorsweep_figures() -> tuple[dict, dict]:
    """The ROSS spec, and rotorsweep's response with its wall time (best of 5)."""
    from rotorsweep.rotor.case import load_case
    from rotorsweep.simulation.response_io import compute_response

    case = load_case(PAPER)
    times = []
    for _ in range(5):
        start = time.perf_counter()
        result = compute_response(case)
        times.append(time.perf_counter() - start)
    w = result.whirl
    spec = rotor_spec(case) | {"speeds": w.speed.tolist()}
    ours = {
        "major": w.major, "time": min(times),
        "criticals": [(r.index, r.speed, r.low, r.high) for r in result.resonances],
    }
    return spec, ours


def print_comparison(speeds: np.ndarray, ours: dict, ross: dict) -> None:
    a, b = ours["major"], np.array(ross["major"])
    scale = a.max(axis=1, keepdims=True)
    print(f"{speeds.size} speeds up to {speeds.max():g} rad/s, {a.shape[1]} nodes; ROSS {ross['version']}")
    print(f"largest difference of the major semi-axis, relative to the largest orbit at that speed: "
          f"{np.max(np.abs(a - b) / scale):.2e}")
    print(f"\n{'#':>2} {'critical (rad/s)':>17} {'rotorsweep peak (m)':>20} {'at (rad/s)':>11} "
          f"{'ROSS peak (m)':>14} {'at (rad/s)':>11} {'rel. diff':>10}")
    for index, critical, low, high in ours["criticals"]:
        inside = (speeds >= low) & (speeds <= high)
        i, j = np.argmax(np.where(inside[:, None], a, -1.0).max(axis=1)), np.argmax(
            np.where(inside[:, None], b, -1.0).max(axis=1))
        print(f"{index:>2} {critical:>17.3f} {a[i].max():>20.6e} {speeds[i]:>11.3f} {b[j].max():>14.6e} "
              f"{speeds[j]:>11.3f} {a[i].max() / b[j].max() - 1:>10.2e}")
    print(f"\nwall time (s): rotorsweep compute_response (grid, critical speeds, peaks, half-power points, "
          f"torques) {ours['time']:.3f}; ROSS run_unbalance_response on the same grid {ross['time']:.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ross-json", action="store_true", help="(child) read rotor JSON on stdin, print ROSS figures")
    parser.add_argument("--ross-python", default=ROSS_PYTHON, help="interpreter of the ROSS venv")
    args = parser.parse_args()
    if args.ross_json:
        print(json.dumps(ross_figures(json.load(sys.stdin))))
        return
    spec, ours = rotorsweep_figures()
    ross = ross_child(__file__, "--ross-json", spec, args.ross_python, ROOT)
    print_comparison(np.array(spec["speeds"]), ours, ross)


if __name__ == "__main__":
    main()
