"""What each drive kind costs on the paper rotor (by hand, not in CI): ``python benchmarks/drives.py``.

1. The right-hand side alone: the median time of one call of ``RunupProblem.rhs`` on the paper
   rotor's 6-mode basis, per drive kind and load, against the constant torque of the paper.
2. Whole runs of the shipped example cases (``cases/paper_*.toml``), each in a fresh subprocess:
   wall time, right-hand-side calls and the time per call.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = ["paper_table2", "paper_induction", "paper_curve", "paper_controlled", "paper_trip"]


def rhs_costs(calls: int = 20000, repeats: int = 7) -> dict[str, float]:
    """Median time (µs) of one right-hand-side call per drive and load."""

    from rotorsweep.analysis.transient import RunupProblem
    from rotorsweep.rotor.case import load_case
    from rotorsweep.rotor.drive import (
        ConstantTorque,
        ControlledSpeed,
        InductionMotor,
        Motor,
        SoftStart,
        SpinLoad,
        TorqueCurve,
    )
    from rotorsweep.rotor.model import build_model
    from rotorsweep.simulation.plan import choose_formulation

    case = load_case(ROOT / "cases" / "paper_table2.toml")
    model = build_model(case)
    dynamics = choose_formulation(case, model, (0.0, 1475.8)).dynamics
    j = model.spin_inertia
    drives = {
        "torque (paper)": (ConstantTorque(0.1, 0.0), SpinLoad()),
        "motor": (Motor(0.2, 2000.0, 0.0), SpinLoad()),
        "induction": (InductionMotor(1570.8, 0.3, 0.25, 0.0), SpinLoad()),
        "curve (5 points)": (TorqueCurve((0.0, 400.0, 800.0, 1200.0, 1600.0), (0.12, 0.12, 0.11, 0.08, 0.0), 0.0),
                             SpinLoad()),
        "torque, soft start": (SoftStart(ConstantTorque(0.1, 0.0), 2.0), SpinLoad()),
        "controlled": (ControlledSpeed(0.0, 60.0, 1400.0, 0.25, j), SpinLoad()),
        "torque, Coulomb load": (ConstantTorque(0.1, 0.0), SpinLoad(0.01)),
        "torque, all loads": (ConstantTorque(0.1, 0.0), SpinLoad(0.01, 1e-6, 5e-8)),
    }
    costs = {}
    for name, (law, load) in drives.items():
        problem = RunupProblem(dynamics, law, load)
        rhs = problem.rhs(1, False)
        y = problem.initial_state()
        y[problem.speed_index] = 700.0
        y[: dynamics.size] = 1e-5
        rhs(1.0, y)
        samples = []
        for _ in range(repeats):
            start = time.perf_counter()
            for _ in range(calls):
                rhs(1.0, y)
            samples.append((time.perf_counter() - start) / calls * 1e6)
        costs[name] = statistics.median(samples)
    return costs


def run_case(name: str) -> dict:
    env = {**os.environ, **{k: "1" for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run.h5"
        script = Path(sys.executable).with_name("rotorsweep")
        proc = subprocess.run([str(script), "run", str(ROOT / "cases" / f"{name}.toml"), "-o", str(out), "--json",
                               "--quiet"], capture_output=True, text=True, env=env)
        if proc.returncode != 0:
            raise RuntimeError(proc.stderr)
        report = json.loads(proc.stdout)
        import h5py

        with h5py.File(out) as f:
            report["nfev"] = int(f.attrs["nfev"])
            report["run_time"] = float(f.attrs["wall_time"])
    return report


def main() -> None:
    costs = rhs_costs()
    base = costs["torque (paper)"]
    print("right-hand side, one call on the paper rotor's 6 modes (median of 7 x 20 000):")
    for name, cost in costs.items():
        print(f"  {name:22} {cost:5.2f} µs  ({(cost / base - 1) * 100:+5.1f} %)")
    print("\nwhole runs (one process each):")
    print(f"  {'case':18} {'outcome':>9} {'final rad/s':>11} {'RHS calls':>9} {'run s':>6} {'µs/call':>7}")
    for name in CASES:
        r = run_case(name)
        print(f"  {name:18} {r['outcome']:>9} {r['final_speed']:11.1f} {r['nfev']:9d} {r['run_time']:6.2f} "
              f"{r['run_time'] / r['nfev'] * 1e6:7.2f}")


if __name__ == "__main__":
    main()
