"""Prescribed-speed run-up of the paper rotor in rotorsweep and in ROSS (run by hand, not in CI).

    python benchmarks/ross_runup.py [--duration 30] [--steps-per-period 40] [--no-refine]
                                    [--ross-python /opt/rossenv/venv/bin/python] [--json out.json]

Both programs run the rotor of ``cases/paper_table2.toml`` (10 Euler-Bernoulli elements, bearings
kxx = kyy = 1e5 N/m, cxx = cyy = 20 N s/m at nodes 1 and 11, 3 g at 25 mm on node 2) up the
prescribed ramp omega(t) = 50 t rad/s (psi = 25 t^2) from rest, over ``--duration`` seconds of the
same ramp (default 30 s: 0 -> 1500 rad/s, the paper's run-up).

* rotorsweep runs in this process (project environment): the case with ``drive.kind = "speed"``,
  ``drive.acceleration = 50``, ``model.order = 2`` (linear structure, gyroscopic terms, exact
  unbalance kinematics) and otherwise its defaults: modal reduction below 1.5 x the top speed and
  DOP853 at rtol = 1e-6.  It runs at the default output rate (2000 samples/s, the headline time),
  sampled at ROSS's time steps (the accuracy cross-check on the same instants), and as a tight
  reference (``REFERENCE``: 10 x cutoff, rtol = 1e-9), sampled at ROSS's steps too.
* ROSS runs in a subprocess of its own venv (this file with ``--ross``): the full linear FE model
  (6 DOFs per node) with the 3 g mass as a massless-inertia disk on node 2, integrated by
  ``Rotor.run_time_response`` with the speed given as an array, i.e. its fixed-step Newmark
  method (average acceleration, gamma = 1/2, beta = 1/4).  The unbalance force is written here from
  x = eps cos psi, y = eps sin psi:  F_x = m eps (omega^2 cos psi + alpha_dot sin psi),
  F_y = m eps (omega^2 sin psi - alpha_dot cos psi), on node 2's x and y DOFs.  The time step is
  ``--steps-per-period`` steps per revolution at the top speed of the span, and a second ROSS run
  at half that step checks the time-step convergence; ``--no-refine`` skips that run and
  rotorsweep's tight reference.

ROSS's Newmark kernels are numba functions compiled on first use in every process (no cache), so
ROSS is warmed up on 50 steps before the timed call; that warm-up is reported separately, as is
rotorsweep's (a 0.05 s run); the runs are sequential (one heavy job at a time).  The tables give,
per forward critical speed, the peak |u| (x deflection) and the peak radial amplitude at node 1
(bearing at z = 0) and the spin speed where it occurs; the speed axis is split at the geometric
means of neighbouring forward critical speeds (of the whole 0 -> 1500 rad/s ramp), as the verdict
does.  Then the peaks relative to rotorsweep's, and the differences of the whole node-1 history on
ROSS's instants.  docs/performance.md (section "Against ROSS") has a run and its discussion.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np
from common import count_steps, ross_shaft_and_bearings, rotor_spec

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "paper_table2.toml"
ROSS_PYTHON = "/opt/rossenv/venv/bin/python"
ACCELERATION = 50.0  # rad/s^2, the paper's ramp: 0 -> 1500 rad/s in 30 s
WARMUP_STEPS = 50
FULL_RAMP_TOP = 1500.0  # rad/s: the bands are those of the paper's whole ramp whatever the span
# rotorsweep's tight reference (as benchmarks/runup.py): every mode below 10 x the top speed, rtol 1e-9
REFERENCE = {"cutoff_ratio": 10.0, "rtol": 1e-9, "atol": 1e-12}


# ---------------------------------------------------------------------------------------------
# shared helpers (both interpreters)


def band_edges(criticals) -> list[float]:
    """Split points of the speed axis: geometric means of neighbouring critical speeds."""
    return [math.sqrt(a * b) for a, b in itertools.pairwise(criticals)]


def peaks(speed: np.ndarray, amplitude: np.ndarray, criticals) -> list[dict | None]:
    """Per critical: largest ``amplitude`` while the speed was in its band, and where (None if never)."""
    edges = [-math.inf, *band_edges(criticals), math.inf]
    out = []
    for lo, hi in itertools.pairwise(edges):
        inside = np.flatnonzero((speed >= lo) & (speed < hi))
        if inside.size == 0:
            out.append(None)
            continue
        k = inside[np.argmax(amplitude[inside])]
        out.append({"amplitude": float(amplitude[k]), "speed": float(speed[k])})
    return out


# ---------------------------------------------------------------------------------------------
# ROSS side (runs in the ROSS venv)


def ross_run(spec: dict) -> dict:
    """Build the rotor in ROSS, run the Newmark run-up(s) and return figures; series go to ``spec['npz']``."""
    import ross as rs

    started = time.perf_counter()
    shaft, bearings = ross_shaft_and_bearings(rs, spec)
    # The unbalance masses as disks without inertia: ROSS's PointMass is a separate node (for
    # support masses), not a mass on a shaft node.  rotorsweep's linear mass matrix has them too.
    disks = [rs.DiskElement(n=u["node"], m=u["mass"], Id=0.0, Ip=0.0) for u in spec["unbalances"]]
    rotor = rs.Rotor(shaft, bearing_elements=bearings, disk_elements=disks)
    build_time = time.perf_counter() - started
    ndof = rotor.number_dof  # DOFs per node: x, y, z, alpha, beta, theta

    def forces(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        omega = spec["initial_speed"] + spec["acceleration"] * t
        psi = spec["initial_speed"] * t + 0.5 * spec["acceleration"] * t**2
        F = np.zeros((t.size, rotor.ndof))
        for u in spec["unbalances"]:
            me, phase = u["mass"] * u["eccentricity"], psi + u["angle"]
            F[:, ndof * u["node"] + 0] += me * (omega**2 * np.cos(phase) + spec["acceleration"] * np.sin(phase))
            F[:, ndof * u["node"] + 1] += me * (omega**2 * np.sin(phase) - spec["acceleration"] * np.cos(phase))
        return omega, F

    def run(steps: int) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        t = np.linspace(0.0, spec["duration"], steps + 1)
        omega, F = forces(t)
        start = time.perf_counter()
        response = rotor.run_time_response(omega, F, t)
        return time.perf_counter() - start, t, omega, response.yout

    # check the hand-written force against ROSS's own helper for the same speed law
    t_check = np.linspace(0.0, spec["duration"], 1001)
    omega_check, F_check = forces(t_check)
    F_ross = rotor.unbalance_force_over_time(
        [u["node"] for u in spec["unbalances"]], [u["mass"] * u["eccentricity"] for u in spec["unbalances"]],
        [u["angle"] for u in spec["unbalances"]], omega_check, t_check,
    ).T
    force_check = float(np.max(np.abs(F_ross - F_check)) / np.max(np.abs(F_check)))

    t_warm = np.arange(WARMUP_STEPS + 1) * spec["dt"]
    start = time.perf_counter()
    rotor.run_time_response(*forces(t_warm), t_warm)
    warmup_time = time.perf_counter() - start

    result = {"version": rs.__version__, "ndof": int(rotor.ndof), "mass": float(rotor.m), "build": build_time,
              "warmup": warmup_time, "force_check": force_check, "runs": []}
    series = {}
    for i, steps in enumerate(spec["steps"]):
        wall, t, omega, y = run(steps)
        node = spec["probe_node"]
        u, v = y[:, ndof * node + 0], y[:, ndof * node + 1]
        result["runs"].append({"steps": steps, "dt": float(t[1] - t[0]), "wall_time": wall})
        series[f"t{i}"], series[f"speed{i}"], series[f"u{i}"], series[f"v{i}"] = t, omega, u, v
        del y
    np.savez(spec["npz"], **series)
    return result


# ---------------------------------------------------------------------------------------------
# rotorsweep side (project environment)


def speed_case(duration: float, output_rate: float | None, **run):
    """The paper case with the prescribed ramp, order 2, over ``duration`` s (``None``: default output rate).

    ``run`` overrides further ``[run]`` keys (the tight-tolerance reference)."""
    from rotorsweep.rotor.case import case_from_dict

    data = tomllib.loads(CASE.read_text())
    del data["drive"]["torque"]  # --set cannot delete a key
    data["drive"].update(kind="speed", acceleration=ACCELERATION, initial_speed=0.0)
    data["model"]["order"] = 2
    data["run"]["duration"] = duration
    if output_rate is None:
        data["run"].pop("output_rate", None)
    else:
        data["run"]["output_rate"] = output_rate
    data["run"].update(run)
    return case_from_dict(data)


def forward_criticals(case, max_speed: float) -> list[float]:
    """Forward critical speeds (rad/s) of the case's linear model up to ``max_speed``."""
    from rotorsweep.analysis.modal import critical_speeds
    from rotorsweep.rotor.model import build_model

    return critical_speeds(build_model(case), max_speed=max_speed).forward.tolist()





def rotorsweep_run(case, path: Path, counter: dict) -> dict:
    import h5py

    from rotorsweep.simulation.runup import run_case

    counter["n"] = 0
    start = time.perf_counter()
    summary = run_case(case, path)
    wall = time.perf_counter() - start
    with h5py.File(path) as f:
        out = {
            "wall_time": wall, "steps": counter["n"], "nfev": int(summary.stats["nfev"]),
            "outcome": summary.outcome, "modes": int(f.attrs["modes_kept"]), "integrator": str(f.attrs["integrator"]),
            "rtol": case.run.rtol, "output_rate": case.run.output_rate,
            "t": f["time"][:], "speed": f["spin/speed"][:], "u": f["response/u"][:, 0], "v": f["response/v"][:, 0],
        }
    return out


def runup_spec(case) -> dict:
    """The rotor and the prescribed ramp that the ROSS side needs, from the resolved case."""
    return rotor_spec(case) | {
        "initial_speed": case.drive.initial_speed, "acceleration": case.drive.acceleration,
        "duration": case.run.duration, "probe_node": 0,
    }


# ---------------------------------------------------------------------------------------------
# report


def fmt_peak(p: dict | None) -> str:
    return "-" if p is None else f"{p['amplitude'] * 1e3:.4f} @ {p['speed']:7.2f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ross", action="store_true", help="(child) read the run spec JSON on stdin, run ROSS")
    parser.add_argument("--ross-python", default=ROSS_PYTHON, help="interpreter of the ROSS venv")
    parser.add_argument("--duration", type=float, default=30.0, help="span of the ramp omega = 50 t (s)")
    parser.add_argument("--steps-per-period", type=int, default=40, help="ROSS steps per revolution at the top speed")
    parser.add_argument("--no-refine", action="store_true", help="skip the ROSS run at half the time step")
    parser.add_argument("--json", type=Path, help="also write the scalar figures to this JSON file")
    args = parser.parse_args()
    if args.ross:
        print(json.dumps(ross_run(json.load(sys.stdin))))
        return

    top = ACCELERATION * args.duration
    ross_steps = math.ceil(args.duration * top * args.steps_per_period / (2 * math.pi))
    dt = args.duration / ross_steps
    counter = count_steps()
    tmp = Path(tempfile.mkdtemp(prefix="ross_runup_"))

    # rotorsweep: warm-up (imports, numba cache), default output rate, then sampled at ROSS's steps
    start = time.perf_counter()
    rotorsweep_run(speed_case(0.05, None), tmp / "warmup.h5", counter)
    rs_warmup = time.perf_counter() - start
    ours = rotorsweep_run(speed_case(args.duration, None), tmp / "default.h5", counter)
    (tmp / "default.h5").unlink()
    matched_case = speed_case(args.duration, 1.0 / dt)
    same = rotorsweep_run(matched_case, tmp / "matched.h5", counter)
    (tmp / "matched.h5").unlink()
    tight = None
    if not args.no_refine:
        tight = rotorsweep_run(speed_case(args.duration, 1.0 / dt, **REFERENCE), tmp / "tight.h5", counter)
        (tmp / "tight.h5").unlink()

    # ROSS in its own venv, after rotorsweep has finished (one heavy job at a time)
    spec = runup_spec(matched_case)
    spec.update(dt=dt, npz=str(tmp / "ross.npz"),
                steps=[ross_steps] if args.no_refine else [ross_steps, 2 * ross_steps])
    child = subprocess.run([args.ross_python, str(Path(__file__).resolve()), "--ross"], input=json.dumps(spec),
                           capture_output=True, text=True, cwd=ROOT, check=False)
    if child.returncode != 0:
        sys.exit(f"ROSS child failed:\n{child.stderr[-4000:]}")
    ross = json.loads(child.stdout.strip().splitlines()[-1])  # ROSS prints banners and progress first
    series = np.load(tmp / "ross.npz")

    criticals = forward_criticals(matched_case, 1.25 * max(top, FULL_RAMP_TOP))
    edges = band_edges(criticals)
    rows = []  # (program, step/tolerance, steps, wall, peaks |u|, peaks radial)
    ours_runs = [("rotorsweep, 2000 samples/s (default)", ours), ("rotorsweep, sampled at ROSS dt", same)]
    if not args.no_refine:
        ours_runs.append(("rotorsweep, tight reference", tight))
    for label, r in ours_runs:
        tol = f"{r['integrator']} rtol {r['rtol']:g}, {r['modes']} modes"
        rows.append((label, tol, r["steps"], r["wall_time"], peaks(r["speed"], np.abs(r["u"]), criticals),
                     peaks(r["speed"], np.hypot(r["u"], r["v"]), criticals)))
    for i, run in enumerate(ross["runs"]):
        s, u, v = series[f"speed{i}"], series[f"u{i}"], series[f"v{i}"]
        per = 2 * math.pi / (top * run["dt"])
        label = f"ROSS {ross['version']} Newmark" + (", dt/2" if i else "")
        rows.append((label, f"dt {run['dt']:.4e} s ({per:.0f}/rev at {top:g})", run["steps"], run["wall_time"],
                     peaks(s, np.abs(u), criticals), peaks(s, np.hypot(u, v), criticals)))

    reach = [k for k, w in enumerate(criticals) if w <= top]
    print(f"Rotor {CASE.relative_to(ROOT)}, prescribed speed omega = {ACCELERATION:g} t rad/s (psi = "
          f"{ACCELERATION / 2:g} t^2) from rest, span 0 -> {args.duration:g} s = 0 -> {top:g} rad/s"
          + ("" if args.duration == 30.0 else " (part of the paper's 30 s ramp; both programs run this span)"))
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores (shared, load average "
          f"{os.getloadavg()[0]:.2f} at the end), Python {platform.python_version()} (rotorsweep) / ROSS venv")
    print("forward critical speeds (rotorsweep, linear model incl. the 3 g mass): "
          + ", ".join(f"{w:.2f}" for w in criticals) + " rad/s; bands split at "
          + ", ".join(f"{e:.2f}" for e in edges) + " rad/s")
    print(f"ROSS model: {ross['ndof']} DOFs, mass {ross['mass']:.6f} kg; hand-written unbalance force vs "
          f"ROSS unbalance_force_over_time: max rel. diff {ross['force_check']:.1e}")
    print(f"warm-up, not in the table: rotorsweep 0.05 s run {rs_warmup:.2f} s; "
          f"ROSS model build {ross['build']:.2f} s, "
          f"first run_time_response ({WARMUP_STEPS} steps, numba compilation) {ross['warmup']:.2f} s\n")

    base = rows[0][3]
    head = f"{'program':38} {'time step / tolerance':32} {'steps':>7} {'wall s':>7} {'ratio':>6}"
    head += "".join(f"  {f'crit {k + 1}: |u| mm @ rad/s':>22}" for k in reach)
    print("peak |u| (x deflection) at node 1 per critical band, and the spin speed of the peak")
    print(head)
    for label, tol, steps, wall, pu, _ in rows:
        print(f"{label:38} {tol:32} {steps:7d} {wall:7.2f} {wall / base:6.2f}"
              + "".join(f"  {fmt_peak(pu[k]):>22}" for k in reach))

    print("\npeak radial amplitude sqrt(u^2 + v^2) at node 1 per critical band")
    print(f"{'program':38}" + "".join(f"  {f'crit {k + 1}: mm @ rad/s':>22}" for k in reach))
    for label, _, _, _, _, pr in rows:
        print(f"{label:38}" + "".join(f"  {fmt_peak(pr[k]):>22}" for k in reach))

    refs = [("rotorsweep sampled at ROSS dt", rows[1])] + ([("rotorsweep tight reference", rows[2])] if tight else [])
    for name, ref in refs:
        print(f"\npeak relative to {name} - 1: |u| / radial")
        print(f"{'program':38}" + "".join(f"  {f'crit {k + 1}':>17}" for k in reach))
        for label, _, _, _, pu, pr in rows:
            cells = [f"{pu[k]['amplitude'] / ref[4][k]['amplitude'] - 1:+.2%} / "
                     f"{pr[k]['amplitude'] / ref[5][k]['amplitude'] - 1:+.2%}" for k in reach]
            print(f"{label:38}" + "".join(f"  {c:>17}" for c in cells))

    # the whole node-1 history on ROSS's instants t_k = k dt
    t0 = series["t0"]

    def on_t0(r: dict) -> tuple[np.ndarray, np.ndarray]:
        return np.interp(t0, r["t"], r["u"]), np.interp(t0, r["t"], r["v"])

    history = {"rotorsweep": on_t0(same), "ROSS dt": (series["u0"], series["v0"])}
    if tight:
        history["rotorsweep tight"] = on_t0(tight)
        history["ROSS dt/2"] = (series["u1"][::2], series["v1"][::2])
    ref_u, ref_v = history["rotorsweep tight" if tight else "rotorsweep"]
    ref_r = np.hypot(ref_u, ref_v)
    scale, rms, rms_r = np.max(np.abs(ref_u)), np.sqrt(np.mean(ref_u**2)), np.sqrt(np.mean(ref_r**2))
    print(f"\nnode-1 history on the instants k dt (max |t difference| {np.max(np.abs(same['t'] - t0)):.1e} s): "
          f"difference of u (phase and amplitude) and of sqrt(u^2+v^2) (amplitude only),\nrelative to max |u| = "
          f"{scale * 1e3:.4f} mm and to the RMS of u and of sqrt(u^2+v^2)"
          + (" of the tight reference" if tight else ""))
    print(f"{'':35} {'u: max':>8} {'RMS':>7} {'radial: max':>12} {'RMS':>7}")
    names = list(history)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            du = history[a][0] - history[b][0]
            dr = np.hypot(*history[a]) - np.hypot(*history[b])
            print(f"{a:>16} - {b:<16} {np.max(np.abs(du)) / scale:8.2%} {np.sqrt(np.mean(du**2)) / rms:7.2%} "
                  f"{np.max(np.abs(dr)) / scale:12.2%} {np.sqrt(np.mean(dr**2)) / rms_r:7.2%}")

    if args.json:
        scalars = {
            "rotorsweep_default": {k: v for k, v in ours.items() if not isinstance(v, np.ndarray)},
            "rotorsweep_matched": {k: v for k, v in same.items() if not isinstance(v, np.ndarray)},
            "rotorsweep_tight": {k: v for k, v in (tight or {}).items() if not isinstance(v, np.ndarray)},
            "ross": ross, "rows": [{"program": r[0], "tolerance": r[1], "steps": r[2], "wall_time": r[3],
                                    "peaks_u": r[4], "peaks_radial": r[5]} for r in rows],
        }
        args.json.write_text(json.dumps(scalars, indent=1))
    (tmp / "ross.npz").unlink()
    for leftover in tmp.iterdir():
        leftover.unlink()
    tmp.rmdir()


if __name__ == "__main__":
    main()
