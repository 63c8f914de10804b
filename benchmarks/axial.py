"""Cost of ``model.axial`` (by hand, not in CI): ``python benchmarks/axial.py [REPEATS]``.

Per condition: the compiled kernel's time per call on the paper case's reduced rotor (median of 20
batches of 2000 calls at 16 random states), and the paper case's ``rotorsweep run`` (whole process,
cached kernels), ``REPEATS`` times each in fresh processes, interleaved: wall and CPU time (the CPU time
is the steadier on a shared machine) and the right-hand-side calls (``nfev``, deterministic).
Results: docs/performance.md.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "paper_table2.toml"
CONDITIONS = ("local", "immovable", "free")


def kernel_time(axial: str) -> float:
    """Median time (s) of one ``equations_of_motion`` call under ``axial``."""
    from rotorsweep.analysis.dynamics import reduce
    from rotorsweep.analysis.kernels import equations_of_motion
    from rotorsweep.analysis.reduction import modal_basis
    from rotorsweep.rotor.case import load_case
    from rotorsweep.rotor.model import build_model

    model = build_model(load_case(CASE, [f"model.axial={axial}"]))
    dyn = reduce(model, modal_basis(model, 1.5 * 1500.0))
    operators = dyn.kernel_operators()
    rng = np.random.default_rng(1)
    n = dyn.size + 1
    states = [np.concatenate([1e-4 * rng.normal(size=n), 0.1 * rng.normal(size=n), np.zeros(3)]) for _ in range(16)]
    for y in states:
        y[2 * n - 1] = 800.0
    nan = float("nan")
    equations_of_motion(states[0], 0.1, nan, 0.0, *operators)
    batches = []
    for _ in range(20):
        start = time.perf_counter()
        for i in range(2000):
            equations_of_motion(states[i % 16], 0.1, nan, 0.0, *operators)
        batches.append((time.perf_counter() - start) / 2000)
    return float(np.median(batches))


def run_time(axial: str, output: Path) -> tuple[float, float, int]:
    """Wall and CPU time (s) and RHS calls of one ``rotorsweep run`` process of the paper case under ``axial``."""
    command = [sys.executable, "-c", "from rotorsweep.ui.cli import app; app()", "run", str(CASE), "-o", str(output),
               "--quiet", "--set", f"model.axial={axial}"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command, check=True, env={**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"})
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    with h5py.File(output) as f:
        return wall, cpu, int(f.attrs["nfev"])


def main() -> None:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    print(f"load average at start {os.getloadavg()[0]:.2f}")
    for axial in CONDITIONS:
        print(f"kernel call, {axial:9s}: {kernel_time(axial) * 1e6:.2f} us")
    with tempfile.TemporaryDirectory() as directory:
        for axial in CONDITIONS:
            run_time(axial, Path(directory) / "warm.h5")  # compile or load the kernels once
        times = {axial: [] for axial in CONDITIONS}
        for _ in range(repeats):
            for axial in CONDITIONS:
                times[axial].append(run_time(axial, Path(directory) / f"{axial}.h5"))
    for axial, values in times.items():
        wall, cpu, calls = np.array(values).T
        print(f"rotorsweep run, {axial:9s}: wall median {np.median(wall):.2f} s ({wall.min():.2f}-{wall.max():.2f}), "
              f"CPU median {np.median(cpu):.2f} s ({cpu.min():.2f}-{cpu.max():.2f}), RHS calls {int(calls[0])}")


if __name__ == "__main__":
    main()
