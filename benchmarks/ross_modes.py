"""Compare rotorsweep's modal analysis of the paper rotor with ROSS (run by hand, not in CI).

    python benchmarks/ross_modes.py [--ross-python /opt/rossenv/venv/bin/python]

The parent (project environment) reads ``cases/paper_table2.toml``, drops the 3 g unbalance
mass (ROSS is given no point mass, so both models are the bare shaft on its bearings), times
rotorsweep, and runs this same file under the ROSS interpreter with ``--ross-json``: that child
reads the rotor parameters as JSON on stdin, builds the ROSS model (Euler-Bernoulli elements:
``shear_effects=False, rotary_inertia=True, gyroscopic=True``), times it and prints its figures as
JSON on its last stdout line.  The parent prints both side by side.  All frequencies in rad/s.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from common import ross_child, ross_shaft_and_bearings

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "cases" / "paper_table2.toml"
ROSS_PYTHON = "/opt/rossenv/venv/bin/python"
MODES = 8
MAX_SPEED = 3000.0  # rad/s
ROOT_RTOL = 1e-10  # ROSS run_critical_speed's Newton tolerance (its default is 5e-3)


def best_time(work, repeats: int = 5):
    """(result, best wall time in s) over ``repeats`` calls."""
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = work()
        times.append(time.perf_counter() - start)
    return result, min(times)


def ross_figures(rotor_data: dict) -> dict:
    """Build the rotor in ROSS and return its figures and wall times (runs in the ROSS venv)."""
    import ross as rs

    def build():
        shaft, bearings = ross_shaft_and_bearings(rs, rotor_data)
        return rs.Rotor(shaft, bearing_elements=bearings)

    rotor, build_time = best_time(build, 3)
    start = time.perf_counter()
    modal = rotor.run_modal(0.0, num_modes=2 * MODES, sparse=False)
    cold_time = time.perf_counter() - start  # ROSS's first solve; it caches results per speed
    speeds = iter(range(100, 200))  # fresh speeds (rad/s) so that the cache is not what is timed
    _, solve_time = best_time(lambda: rotor.run_modal(float(next(speeds)), num_modes=2 * MODES, sparse=False), 3)
    critical, critical_time = best_time(lambda: rotor.run_critical_speed(num_modes=2 * MODES, rtol=ROOT_RTOL), 1)
    grid = [MAX_SPEED * i / 60 for i in range(61)]
    _, campbell_time = best_time(lambda: rotor.run_campbell(grid, frequencies=MODES), 1)
    return {
        "version": rs.__version__,
        "wn_at_rest": [float(w) for w in modal.wn[:MODES]],
        "wd_at_rest": [float(w) for w in modal.wd[:MODES]],
        "critical_speeds": [float(s) for s in critical.wd()],
        "critical_whirl": [str(w) for w in critical.whirl_direction],
        "critical_damping_ratio": [float(z) for z in critical.damping_ratio],
        "time": {
            "build": build_time, "cold": cold_time, "solve": solve_time,
            "critical_speeds": critical_time, "campbell_61": campbell_time,
        },
    }


def rotorsweep_figures():
    """The paper case without its unbalance mass, its rotor parameters, and rotorsweep's figures."""
    import numpy as np

    from rotorsweep.analysis import modal
    from rotorsweep.rotor.case import case_from_dict, case_to_dict, load_case
    from rotorsweep.rotor.model import build_model

    data = case_to_dict(load_case(PAPER))
    data.pop("unbalance")
    case = case_from_dict(data)
    rotor_data = {
        "length": case.shaft.length, "radius": case.shaft.radius, "elements": case.shaft.elements,
        "density": case.material.density, "youngs_modulus": case.material.youngs_modulus,
        "bearings": [
            {"node": b.node - 1, "kxx": b.kxx, "kyy": b.kyy, "cxx": b.cxx, "cyy": b.cyy} for b in case.bearing
        ],
    }
    model, build_time = best_time(lambda: build_model(case))
    undamped = modal.natural_frequencies(model)[:MODES]
    at_rest = modal.campbell(model, [0.0], MODES)
    wd, zeta = at_rest.frequency[0], at_rest.damping_ratio[0]
    _, solve_time = best_time(lambda: modal.campbell(model, [100.0], MODES))
    critical, critical_time = best_time(lambda: modal.critical_speeds(model, MAX_SPEED))
    _, campbell_time = best_time(lambda: modal.campbell(model, np.linspace(0.0, MAX_SPEED, 61), MODES))
    figures = {
        "undamped_at_rest": undamped.tolist(),
        "wn_at_rest": (wd / np.sqrt(1 - zeta**2)).tolist(),  # |lambda|, as ROSS's wn
        "wd_at_rest": wd.tolist(),
        "critical_speeds": critical.speed.tolist(),
        "critical_whirl": ["Forward" if w > 0 else "Backward" for w in critical.whirl],
        "critical_damping_ratio": critical.damping_ratio.tolist(),
        "time": {
            "build": build_time, "solve": solve_time, "critical_speeds": critical_time, "campbell_61": campbell_time,
        },
    }
    return rotor_data, figures


def print_comparison(ours: dict, ross: dict) -> None:
    def rows(title: str, key: str, unit: str = "rad/s", whirl: bool = False) -> None:
        print(f"\n{title}")
        head = f"{'#':>2} {f'rotorsweep ({unit})':>19} {f'ROSS ({unit})':>14} {'rel. diff':>10}"
        print(head + ("  whirl (rotorsweep / ROSS)" if whirl else ""))
        for i, (a, b) in enumerate(zip(ours[key], ross[key])):
            tail = f"  {ours['critical_whirl'][i]} / {ross['critical_whirl'][i]}" if whirl else ""
            digits = ".4f" if unit == "rad/s" else ".6g"
            print(f"{i + 1:>2} {a:>19{digits}} {b:>14{digits}} {a / b - 1:>10.2e}{tail}")

    print("rotorsweep undamped natural frequencies at rest, K_s X = w^2 M X (rad/s):")
    print("   " + "  ".join(f"{w:.4f}" for w in ours["undamped_at_rest"]))
    rows("Natural frequencies at rest, wn = |lambda| of the damped problem", "wn_at_rest")
    rows("Damped natural frequencies at rest, wd = Im lambda", "wd_at_rest")
    rows(f"Critical speeds, wd(Omega) = Omega, up to {MAX_SPEED:g} rad/s", "critical_speeds", whirl=True)
    rows("Damping ratio at the critical speeds", "critical_damping_ratio", unit="1")
    t, r = ours["time"], ross["time"]
    print(f"\nWall time (s, best of repeats)        rotorsweep  ROSS {ross['version']}")
    print(f"  build model                        {t['build']:>10.4f} {r['build']:>8.3f}")
    print(f"  first modal solve (cold)           {'':>10} {r['cold']:>8.3f}")
    print(f"  one modal solve at 100 rad/s       {t['solve']:>10.4f} {r['solve']:>8.3f}")
    print(f"  critical speeds (8, up to {MAX_SPEED:g})    {t['critical_speeds']:>10.4f} {r['critical_speeds']:>8.3f}")
    print(f"  Campbell, 61 speeds x {MODES} modes       {t['campbell_61']:>10.4f} {r['campbell_61']:>8.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ross-json", action="store_true", help="(child) read rotor JSON on stdin, print ROSS figures")
    parser.add_argument("--ross-python", default=ROSS_PYTHON, help="interpreter of the ROSS venv")
    args = parser.parse_args()
    if args.ross_json:
        print(json.dumps(ross_figures(json.load(sys.stdin))))
        return
    rotor_data, ours = rotorsweep_figures()
    ross = ross_child(__file__, "--ross-json", rotor_data, args.ross_python, ROOT)
    print_comparison(ours, ross)


if __name__ == "__main__":
    main()
