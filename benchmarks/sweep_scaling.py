"""Sweep scaling benchmark (by hand, not in CI): ``python benchmarks/sweep_scaling.py``.

Runs the same 16-point sweep of short run-ups (``cases/paper_table2.toml``, the unbalance mass
varied, ``--duration`` s each) on a local process pool and on a ``distributed.LocalCluster``
(loopback, one thread per worker process), each with 1 and 2 workers, and prints per setup:

* start-up: from creating the pool (or cluster and client) to the first result of a no-op task;
* overhead per task: wall time of ``--noops`` no-op tasks divided by their number (the pool
  round trip: pickling, queues or the scheduler, result transfer);
* the sweep's wall time (workers already started), its speed-up over 1 worker, and the
  mean run time of a point (its file's ``wall_time``: it grows when the workers share the cores
  with other work), and the overhead per point: ``(workers x wall - sum of run times) / points``.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import tempfile
import time
from pathlib import Path

from rotorsweep.studies.executors import dask_runner, local_runner
from rotorsweep.studies.sweep import build_study, run_sweep

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "paper_table2.toml"


@contextlib.contextmanager
def runner_on(kind: str, workers: int):
    """A started runner of ``kind`` (local | dask) with ``workers`` worker processes."""
    if kind == "local":
        runner = local_runner(workers)
        try:
            yield runner
        finally:
            runner.close()
        return
    import distributed

    with distributed.LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None,
        silence_logs=40,
    ) as cluster:
        runner = dask_runner(cluster.scheduler_address)
        try:
            yield runner
        finally:
            runner.close()


def drain(runner) -> None:
    for _, _, error in runner.completed():
        assert error is None, error


def measure(kind: str, workers: int, study, noops: int) -> dict:
    """Start-up, no-op overhead and sweep wall time of one setup."""
    started = time.perf_counter()
    with runner_on(kind, workers) as runner:
        for i in range(workers):  # every worker up and answering
            runner.submit(i, abs, -i)
        drain(runner)
        startup = time.perf_counter() - started
        t0 = time.perf_counter()
        for i in range(noops):
            runner.submit(i, abs, -i)
        drain(runner)
        per_noop = (time.perf_counter() - t0) / noops
        with tempfile.TemporaryDirectory() as directory:
            t0 = time.perf_counter()
            result = run_sweep(study, directory, runner)
            wall = time.perf_counter() - t0
    assert all(row.outcome in ("passed", "captured", "incomplete") for row in result.rows)
    own = sum(row.wall_time for row in result.rows)
    points = len(result.rows)
    return {"startup": startup, "noop": per_noop, "wall": wall, "own": own, "overhead": (workers * wall - own) / points}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=16)
    parser.add_argument("--duration", type=float, default=4.0, help="simulated time per point (s)")
    parser.add_argument("--noops", type=int, default=200)
    args = parser.parse_args()
    masses = ",".join(f"{(k + 1) * 1e-3:.3g}" for k in range(args.points))
    study = build_study(CASE, [f"unbalance.0.mass={masses}"], overrides=[f"run.duration={args.duration}"])
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores; {args.points} points of "
          f"{args.duration} s (paper case, unbalance 1..{args.points} g)")
    print(f"{'executor':<8} {'workers':>7} {'start-up s':>10} {'no-op ms':>9} {'sweep s':>8} {'speed-up':>8} "
          f"{'run/point s':>11} {'overhead/point s':>16}")
    for kind in ("local", "dask"):
        single = None
        for workers in (1, 2):
            m = measure(kind, workers, study, args.noops)
            single = single or m["wall"]
            print(f"{kind:<8} {workers:>7} {m['startup']:>10.2f} {1e3 * m['noop']:>9.2f} {m['wall']:>8.2f} "
                  f"{single / m['wall']:>8.2f} {m['own'] / args.points:>11.3f} {m['overhead']:>16.3f}")


if __name__ == "__main__":
    main()
