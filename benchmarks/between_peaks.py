"""Accuracy between the peaks and at the bearings (by hand, not in CI): ``python benchmarks/between_peaks.py``.

Runs the paper case (and a 12 g unbalance at node 3 driven at 0.12 N m) at the defaults and with
``run.cutoff_ratio = 12`` (16 modes, the converged reference), each in a fresh subprocess, and
compares what a user reads:

* every node's 1X orbit (major semi-axis, order-tracked over 8 revolutions either side) at
  250, 400, 650, 800, 1300 and 1450 rad/s, as a fraction of the shaft's largest 1X orbit there;
* the bearing load magnitudes ``sqrt(F_x^2 + F_y^2)`` at every sample where the reference exceeds
  10 % of its own maximum over the run;
* the per-critical peaks and the final speed; and the median run time of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "paper_table2.toml"
SPEEDS = (250.0, 400.0, 650.0, 800.0, 1300.0, 1450.0)
REFERENCE = ["run.cutoff_ratio=12"]
CASES = {
    "paper 3 g": [],
    "12 g at node 3, 0.12 N m": ["unbalance.0.mass=12e-3", "unbalance.0.node=3", "drive.torque=0.12"],
}


def one(overrides: list[str], output: str) -> dict:
    """Run one configuration in this process; return the figures and keep the file."""
    import time

    from rotorsweep.rotor.case import load_case
    from rotorsweep.simulation.runup import run_case

    start = time.perf_counter()
    summary = run_case(load_case(CASE, overrides), output)
    v = summary.verdict
    return {"wall_time": time.perf_counter() - start, "final_speed": v.final_speed, "peaks": v.peak_amplitude.tolist(),
            "bearing_peaks": v.peak_bearing_load.tolist()}


def run(overrides: list[str], output: Path) -> dict:
    env = {**os.environ, **{k: "1" for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}}
    proc = subprocess.run([sys.executable, __file__, "--one", str(output), *overrides], capture_output=True,
                          text=True, check=True, env=env)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def tracked_orbits(path: Path) -> np.ndarray:
    """Major semi-axis (m) of every node's 1X orbit at ``SPEEDS``: (speeds, nodes)."""
    import h5py

    from rotorsweep.analysis.harmonic import orbit_axes, tracked_1x

    with h5py.File(path) as f:
        t, angle, speed = f["time"][()], f["spin/angle"][()], f["spin/speed"][()]
        u, v = f["response/u"][()], f["response/v"][()]
    rows = []
    for target in SPEEDS:
        at = float(t[np.argmax(speed >= target)])
        rows.append(orbit_axes(tracked_1x(t, angle, u, at), tracked_1x(t, angle, v, at))[0])
    return np.array(rows)


def bearing_loads(path: Path) -> np.ndarray:
    import h5py

    with h5py.File(path) as f:
        return np.hypot(f["bearing/force_x"][()], f["bearing/force_y"][()])


def compare(name: str, overrides: list[str], repeat: int, tmp: Path) -> dict:
    ref_file, run_file = tmp / "ref.h5", tmp / "run.h5"
    ref = run(overrides + REFERENCE, ref_file)
    runs = [run(overrides, run_file) for _ in range(repeat)]
    orbit_ref, orbit = tracked_orbits(ref_file), tracked_orbits(run_file)
    orbit_error = np.abs(orbit - orbit_ref).max(axis=1) / orbit_ref.max(axis=1)
    load_ref, load = bearing_loads(ref_file), bearing_loads(run_file)
    loud = load_ref > 0.1 * load_ref.max(axis=0)
    load_error = np.abs(load - load_ref)[loud] / load_ref[loud]
    last = runs[-1]
    peak_error = max(abs(a / b - 1) for a, b in zip(last["peaks"], ref["peaks"]))
    figures = {
        "orbit_error": dict(zip(map(str, SPEEDS), orbit_error.tolist())),
        "bearing_load_error_max": float(load_error.max()),
        "bearing_load_error_p99": float(np.quantile(load_error, 0.99)),
        "peak_error": peak_error,
        "final_speed_error": abs(last["final_speed"] / ref["final_speed"] - 1),
        "wall_time": statistics.median(r["wall_time"] for r in runs),
        "reference_wall_time": ref["wall_time"],
    }
    print(f"{name}: 1X orbit error / largest orbit at " + ", ".join(
        f"{s:.0f}: {e * 100:.2f} %" for s, e in zip(SPEEDS, orbit_error)))
    print(f"  bearing load error where > 10 % of its maximum: max {figures['bearing_load_error_max'] * 100:.2f} %, "
          f"99th percentile {figures['bearing_load_error_p99'] * 100:.2f} %")
    print(f"  peaks {figures['peak_error'] * 100:.3f} %, final speed {figures['final_speed_error'] * 100:.4f} %; "
          f"run time {figures['wall_time']:.2f} s (median of {repeat}), reference {ref['wall_time']:.2f} s")
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    parser.add_argument("--one", nargs="+", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one is not None:
        print(json.dumps(one(args.one[1:], args.one[0])))
        return
    with tempfile.TemporaryDirectory() as tmp:
        results = {name: compare(name, overrides, args.repeat, Path(tmp)) for name, overrides in CASES.items()}
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
