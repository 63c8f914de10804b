"""Memory is flat in the simulated duration (by hand, not in CI): ``python benchmarks/memory.py``.

Runs the paper rotor at a prescribed 200 rad/s (so a long run neither runs away in speed nor
changes its step size) for 30, 300 and 3000 s simulated at 20 samples/s, each in a fresh process,
and prints the peak resident set size and the run time.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DURATIONS = (30.0, 300.0, 3000.0)
OVERRIDES = ['drive.kind="speed"', "drive.initial_speed=200.0", "run.output_rate=20.0"]


def one(duration: float, output: str) -> dict:
    import tomllib

    from rotorsweep.rotor.case import apply_overrides, case_from_dict
    from rotorsweep.simulation.runup import run_case

    data = tomllib.loads((ROOT / "cases" / "paper_table2.toml").read_text())
    del data["drive"]["torque"]  # the paper's torque drive becomes a prescribed speed
    data = apply_overrides(data, [*OVERRIDES, f"run.duration={duration}"])
    start = time.perf_counter()
    summary = run_case(case_from_dict(data), output)
    return {"duration": duration, "wall_time": time.perf_counter() - start, "nfev": summary.stats["nfev"],
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}


def main() -> None:
    if len(sys.argv) == 4 and sys.argv[1] == "--one":
        print(json.dumps(one(float(sys.argv[2]), sys.argv[3])))
        return
    env = {**os.environ, **{k: "1" for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}}
    print(f"{'simulated s':>11} {'samples':>8} {'RHS calls':>10} {'run s':>7} {'peak RSS MB':>11}")
    with tempfile.TemporaryDirectory() as tmp:
        for duration in DURATIONS:
            proc = subprocess.run([sys.executable, __file__, "--one", str(duration), str(Path(tmp) / "run.h5")],
                                  capture_output=True, text=True, check=True, env=env)
            r = json.loads(proc.stdout.strip().splitlines()[-1])
            print(f"{duration:11.0f} {int(duration * 20) + 1:8d} {r['nfev']:10d} {r['wall_time']:7.1f} "
                  f"{r['peak_rss_mb']:11.0f}", flush=True)


if __name__ == "__main__":
    main()
