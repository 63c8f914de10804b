"""Run-up speed and accuracy benchmark (by hand, not in CI): ``python benchmarks/runup.py``.

Every configuration runs ``rotorsweep.simulation.runup.run_case`` in a fresh subprocess (so peak RSS
is that run's) on ``cases/paper_table2.toml`` with ``--set`` overrides, and prints wall time,
integration steps, right-hand-side calls, the per-critical peaks and final speed, their
deviation from a tight-tolerance reference of the same case, and peak RSS.

The reference is the modal formulation with ``cutoff_ratio = 10`` (every mode below ten
times the top speed, 14 modes for the paper rotor instead of 6) at ``rtol = 1e-9``: the
unreduced finite-element system cannot serve, since at ``rtol = 1e-9`` Radau resolves its
undamped mesh modes (up to 2e5 rad/s) and needs about 1.2e6 right-hand-side calls per
simulated second (measured: 107 s of wall time for 1 s).  Each configuration but the references
runs ``--repeat`` times (default 3; the median and the spread of the wall time are printed: this
VM's run-to-run spread is 10-30 %), and the last line times the whole ``rotorsweep run`` process
on the paper case, start-up included.  ``--quick`` runs a subset.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import count_steps

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "paper_table2.toml"
REFERENCE = ["run.cutoff_ratio=10", "run.rtol=1e-9", "run.atol=1e-12"]

# name, overrides, reference name (None: no accuracy comparison)
CONFIGS = [
    ("ref 3 g", REFERENCE, None),
    ("3 g (paper)", [], "ref 3 g"),
    ("3 g, order 2", ["model.order=2"], None),
    ("ref 6 g", REFERENCE + ["unbalance.0.mass=6e-3"], None),
    ("6 g", ["unbalance.0.mass=6e-3"], "ref 6 g"),
    ("ref 20 g", REFERENCE + ["unbalance.0.mass=20e-3"], None),
    ("20 g", ["unbalance.0.mass=20e-3"], "ref 20 g"),
    ("20 elements", ["shaft.elements=20"], None),
    ("40 elements", ["shaft.elements=40"], None),
    ("10 s", ["run.duration=10"], None),
    ("60 s", ["run.duration=60"], None),
    ("ref gravity", REFERENCE + ["model.gravity=[0.0, -9.81]"], None),
    ("gravity", ["model.gravity=[0.0, -9.81]"], "ref gravity"),
    ("gravity, order 2", ["model.gravity=[0.0, -9.81]", "model.order=2"], None),
    ("held at rest", ["drive.torque=0.05", "drive.load_torque=0.1", "run.duration=0.5"], None),
    ("run-down, stop", ["drive.torque=0.0", "drive.initial_speed=50.0", "drive.load_torque=0.1", "run.duration=1.2"],
     None),
]
QUICK = {"3 g (paper)", "3 g, order 2", "6 g", "20 g", "gravity", "gravity, order 2", "held at rest", "run-down, stop"}


def one(overrides: list[str]) -> dict:
    """Run one configuration in this process and return its figures (called in a subprocess)."""
    import h5py

    from rotorsweep.simulation.runup import run_case

    steps = count_steps()

    case = paper_case(overrides)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run.h5"
        start, cpu_start = time.perf_counter(), time.process_time()
        summary = run_case(case, out)
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
        with h5py.File(out) as f:
            modes = int(f.attrs["modes_kept"])
    v = summary.verdict
    return {
        "wall_time": wall,
        "cpu_time": cpu,
        "steps": steps["n"],
        "nfev": summary.stats["nfev"],
        "modes": modes,
        "outcome": summary.outcome,
        "final_speed": v.final_speed,
        "stop_time": v.stop_time,
        "peaks": v.peak_amplitude.tolist(),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }


def paper_case(overrides: list[str]):
    """The paper case with its bearings and unbalance placed by ``z`` (so a finer mesh keeps them in place)."""
    import tomllib

    from rotorsweep.rotor.case import apply_overrides, case_from_dict

    data = tomllib.loads(CASE.read_text())
    length, elements = data["shaft"]["length"], data["shaft"]["elements"]
    for item in data["bearing"] + data["unbalance"]:
        item["z"] = (item.pop("node") - 1) * length / elements
    return case_from_dict(apply_overrides(data, overrides))


def run_config(overrides: list[str]) -> dict:
    """One configuration in a fresh subprocess with single-threaded BLAS, as the CLI sets it."""
    env = {**os.environ, **{v: "1" for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}}
    proc = subprocess.run([sys.executable, __file__, "--one", *overrides], capture_output=True, text=True,
                          check=True, env=env)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def cli_wall_time() -> float:
    """Wall time (s) of the whole ``rotorsweep run cases/paper_table2.toml --quiet`` process."""
    script = Path(sys.executable).with_name("rotorsweep")
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run([str(script), "run", str(CASE), "-o", str(Path(tmp) / "run.h5"), "--quiet"], check=True)
        return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="only the default-tolerance paper cases")
    parser.add_argument("--repeat", type=int, default=3, help="runs per configuration (references: one)")
    parser.add_argument("--one", nargs="*", help=argparse.SUPPRESS)
    parser.add_argument("--json", type=Path, help="also write all figures to this JSON file")
    args = parser.parse_args()
    if args.one is not None:
        print(json.dumps(one(args.one)))
        return

    results: dict[str, dict] = {}
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"{platform.python_implementation()} {platform.python_version()}, one process per run, "
          f"load average {os.getloadavg()[0]:.2f} at start; wall and CPU: median of {args.repeat} runs "
          f"(references: 1), 'spread': fastest-slowest wall")
    header = (f"{'configuration':16} {'wall s':>7} {'spread s':>10} {'CPU s':>6} {'steps':>7} {'RHS calls':>9} "
              f"{'modes':>5} {'outcome':>9} {'final rad/s':>11} {'d final':>8} {'max d peak':>10} "
              f"{'peaks mm':>24} {'RSS MB':>7}")
    print(header)
    for name, overrides, reference in CONFIGS:
        if args.quick and name not in QUICK:
            continue
        runs = [run_config(overrides) for _ in range(1 if name.startswith("ref") else args.repeat)]
        r = dict(runs[-1])
        walls = sorted(x["wall_time"] for x in runs)
        r["wall_time"] = statistics.median(walls)
        r["cpu_time"] = statistics.median(x["cpu_time"] for x in runs)
        r["wall_times"] = walls
        results[name] = r
        d_final = d_peak = ""
        if reference in results:
            ref = results[reference]
            d_final = f"{abs(r['final_speed'] / ref['final_speed'] - 1) * 100:.3f}%"
            rel = [abs(a / b - 1) for a, b in zip(r["peaks"], ref["peaks"]) if b > 0]
            d_peak = f"{max(rel) * 100:.3f}%" if rel else "-"
        peaks = "/".join(f"{p * 1e3:.3f}" for p in r["peaks"])
        spread = f"{walls[0]:.2f}-{walls[-1]:.2f}"
        print(f"{name:16} {r['wall_time']:7.2f} {spread:>10} {r['cpu_time']:6.2f} {r['steps']:7d} {r['nfev']:9d} "
              f"{r['modes']:5d} {r['outcome']:>9} {r['final_speed']:11.2f} {d_final:>8} {d_peak:>10} {peaks:>24} "
              f"{r['peak_rss_mb']:7.0f}", flush=True)
    walls = sorted(cli_wall_time() for _ in range(args.repeat))
    results["cli"] = {"wall_times": walls}
    print(f"`rotorsweep run cases/paper_table2.toml --quiet`, whole process (start-up, imports, cached kernels, "
          f"run, file): median {statistics.median(walls):.2f} s, spread {walls[0]:.2f}-{walls[-1]:.2f} s")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
