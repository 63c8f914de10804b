"""Cost of bearing coefficient tables (by hand, not in CI): ``python benchmarks/bearing_tables.py``.

1. The compiled right-hand side per call: the paper rotor's reduced operators with constant
   bearings, and the same operators with a coefficient table of 8 speeds (the kernel then
   interpolates the bearing operators at the spin speed and adds their parametric power).
2. Whole run-ups (``run_case`` in a fresh subprocess, ``--repeat`` times, least wall time):
   the paper case; the paper case with its coefficients given as constant 8-point tables (the
   same physics through the table path); and
   ``cases/fluid_film_bearings.toml``, against the same case with its coefficients frozen at their
   values at rest (constant bearings).  Wall time, right-hand-side calls and time per call.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "cases" / "paper_table2.toml"
FLUID_FILM = ROOT / "cases" / "fluid_film_bearings.toml"
SPEEDS = [0.0, 100.0, 200.0, 400.0, 600.0, 800.0, 1000.0, 1500.0]


def constant_tables() -> list[str]:
    """Overrides giving the paper case's bearing coefficients as tables of equal values."""
    overrides = []
    for b in (0, 1):
        overrides.append(f"bearing.{b}.speeds={SPEEDS}")
        for key, value in (("kxx", 1e5), ("kyy", 1e5), ("cxx", 20.0), ("cyy", 20.0)):
            overrides.append(f"bearing.{b}.{key}={[value] * len(SPEEDS)}")
    return overrides


FROZEN = "frozen"  # the case's bearing coefficients frozen at their values at rest: constant bearings
CONFIGS = [
    ("paper (constant)", PAPER, []),
    ("paper, constant tables", PAPER, constant_tables()),
    ("fluid-film, frozen at rest", FLUID_FILM, [FROZEN]),
    ("fluid-film tables", FLUID_FILM, []),
]


def kernel_costs(calls: int) -> dict:
    """Microseconds per compiled right-hand-side call, constant bearings and the same with a table."""
    from rotorsweep.analysis.dynamics import reduce
    from rotorsweep.analysis.reduction import modal_basis
    from rotorsweep.analysis.transient import RunupProblem
    from rotorsweep.rotor.case import load_case
    from rotorsweep.rotor.drive import ConstantTorque
    from rotorsweep.rotor.model import build_model

    plain = build_model(load_case(PAPER))
    tabled = build_model(load_case(PAPER, constant_tables()))
    basis = modal_basis(plain, 2250.0)  # the paper run's 6 modes, for both
    problems = {name: RunupProblem(reduce(model, basis), ConstantTorque(0.1, 0.0))
                for name, model in (("constant", plain), ("table", tabled))}
    out = {name: float("inf") for name in problems}
    for _ in range(10):  # alternated, best of 10: the machine is shared
        for name, problem in problems.items():
            rhs = problem.rhs(1, False)
            y = problem.initial_state()
            y[: basis.shape[1]] = 1e-4
            y[problem.speed_index] = 450.0  # inside the table
            rhs(0.0, y)
            start = time.perf_counter()
            for _ in range(calls):
                rhs(0.0, y)
            out[name] = min(out[name], (time.perf_counter() - start) / calls * 1e6)
    return out


def frozen_at_rest(case):
    """``case`` with every bearing coefficient table replaced by its value at rest (constant bearings)."""
    from rotorsweep.rotor.case import case_from_dict, case_to_dict

    data = case_to_dict(case)
    for bearing in data["bearing"]:
        speeds = bearing.pop("speeds", None)
        for key, value in bearing.items():
            if isinstance(value, list):
                bearing[key] = float(np.interp(0.0, speeds, value))
    return case_from_dict(data)


def one(case: str, overrides: list[str]) -> dict:
    """Run one configuration in this process and return its figures (called in a subprocess)."""
    import tempfile

    import h5py

    from rotorsweep.rotor.case import load_case
    from rotorsweep.simulation.runup import run_case

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.h5"
        start = time.perf_counter()
        loaded = frozen_at_rest(load_case(case)) if overrides == [FROZEN] else load_case(case, overrides)
        run_case(loaded, path)
        wall = time.perf_counter() - start
        with h5py.File(path) as f:
            return {"wall": wall, "nfev": int(f.attrs["nfev"]), "modes": int(f.attrs["modes_kept"]),
                    "final_speed": float(f["spin/speed"][-1]), "peaks": f["verdict/peak_amplitude"][()].tolist()}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--calls", type=int, default=100_000)
    parser.add_argument("--one", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(one(args.one[0], json.loads(args.one[1]))))
        return
    costs = kernel_costs(args.calls)
    print(f"rhs call: constant {costs['constant']:.2f} us, table {costs['table']:.2f} us "
          f"({100 * (costs['table'] / costs['constant'] - 1):+.1f} %)")
    base = None
    for name, case, overrides in CONFIGS:
        runs = []
        for _ in range(args.repeat):
            text = subprocess.run([sys.executable, __file__, "--one", str(case), json.dumps(overrides)],
                                  capture_output=True, text=True, check=True, cwd=ROOT).stdout
            runs.append(json.loads(text.splitlines()[-1]))
        wall = min(r["wall"] for r in runs)  # the least disturbed run: the machine is shared
        r = runs[-1]
        per_call = wall / r["nfev"] * 1e6
        base = base or wall
        if name.startswith("fluid-film, frozen"):
            base = wall  # the fluid-film table run is compared with its frozen twin
        print(f"{name:24s} wall {wall:6.2f} s ({100 * (wall / base - 1):+5.1f} %, spread "
              f"{max(x['wall'] for x in runs) - min(x['wall'] for x in runs):.2f} s)  modes {r['modes']:2d}  "
              f"nfev {r['nfev']:7d}  {per_call:5.2f} us/call  final {r['final_speed']:.4f} rad/s  "
              f"peaks {[f'{p:.4e}' for p in r['peaks']]}")


if __name__ == "__main__":
    main()
