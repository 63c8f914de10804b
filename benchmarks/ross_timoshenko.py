"""The Timoshenko shaft side by side with ROSS: the stubby rotor's modes at 0 and 4000 rev/min (run by hand).

    python benchmarks/ross_timoshenko.py [--ross-python /opt/rossenv/venv/bin/python]

The parent reads ``cases/stubby_rotor.toml`` (steel, L/D = 5, a disk at mid-span, ``shaft.beam =
"timoshenko"``) without its unbalance mass (ROSS is given no point mass), computes rotorsweep's damped
natural frequencies at rest and at 4000 rev/min, once with the Timoshenko and once with the
Euler-Bernoulli element, and runs this file under the ROSS interpreter with ``--ross-json``: the child
builds the same rotor from ROSS's shaft elements with ``shear_effects=True, rotary_inertia=True,
gyroscopic=True`` (Hutchinson's shear coefficient, as rotorsweep), its disk and bearings, and prints
ROSS's frequencies as JSON on its last stdout line.  All frequencies in rad/s.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from common import ross_child, rotor_spec

ROOT = Path(__file__).resolve().parents[1]
STUBBY = ROOT / "cases" / "stubby_rotor.toml"
ROSS_PYTHON = "/opt/rossenv/venv/bin/python"
MODES = 6
SPEEDS = (0.0, 4000.0 * 2.0 * math.pi / 60.0)  # rad/s: at rest and 4000 rev/min


def ross_figures(spec: dict) -> dict:
    """The rotor in ROSS (runs in the ROSS venv): damped natural frequencies at each of ``SPEEDS``, with each of
    ROSS's shear coefficients."""
    import ross as rs

    material = rs.Material(name="steel", rho=spec["density"], E=spec["youngs_modulus"], Poisson=spec["poisson_ratio"])
    length = spec["length"] / spec["elements"]
    disks = [rs.DiskElement(n=d["node"], m=d["mass"], Id=d["diametral_inertia"], Ip=d["polar_inertia"])
             for d in spec["disks"]]
    bearings = [rs.BearingElement(n=b["node"], kxx=b["kxx"], kyy=b["kyy"], cxx=b["cxx"], cyy=b["cyy"])
                for b in spec["bearings"]]
    figures = {"version": rs.__version__}
    for method in ("hutchinson", "cowper"):
        shaft = [rs.ShaftElement(L=length, idl=0.0, odl=2 * spec["radius"], material=material, shear_effects=True,
                                 rotary_inertia=True, gyroscopic=True, shear_method_calc=method)
                 for _ in range(spec["elements"])]
        rotor = rs.Rotor(shaft, disks, bearings)
        figures[method] = [[float(w) for w in rotor.run_modal(speed, num_modes=2 * MODES, sparse=False).wd[:MODES]]
                           for speed in SPEEDS]
    return figures


def rotorsweep_figures() -> tuple[dict, dict]:
    """The stubby case without its unbalance, its parameters for ROSS, and rotorsweep's frequencies."""
    from rotorsweep.analysis import modal
    from rotorsweep.rotor.case import case_from_dict, case_to_dict, load_case
    from rotorsweep.rotor.model import build_model

    data = case_to_dict(load_case(STUBBY))
    data.pop("unbalance")
    case = case_from_dict(data)
    spec = {
        **rotor_spec(case), "poisson_ratio": case.material.resolved_poisson_ratio(),
        "disks": [{"node": d.node - 1, "mass": d.mass, "polar_inertia": d.polar_inertia,
                   "diametral_inertia": d.diametral_inertia} for d in case.disk],
    }
    figures = {}
    for beam in ("timoshenko", "euler-bernoulli"):
        data["shaft"]["beam"] = beam
        model = build_model(case_from_dict(data))
        figures[beam] = [modal.campbell(model, [speed], MODES).frequency[0].tolist() for speed in SPEEDS]
    return spec, figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ross-json", action="store_true", help="(child) read rotor JSON on stdin, print ROSS figures")
    parser.add_argument("--ross-python", default=ROSS_PYTHON, help="interpreter of the ROSS venv")
    args = parser.parse_args()
    if args.ross_json:
        import json
        import sys

        print(json.dumps(ross_figures(json.loads(sys.stdin.read()))))
        return
    spec, ours = rotorsweep_figures()
    ross = ross_child(__file__, "--ross-json", spec, args.ross_python, ROOT / "benchmarks")
    print(f"ROSS {ross['version']}; rotorsweep's shear coefficient is Hutchinson's (docs/model.md, sect. 13)")
    for k, speed in enumerate(SPEEDS):
        print(f"\nDamped natural frequencies at {speed:.1f} rad/s ({speed * 60 / (2 * math.pi):.0f} rev/min), rad/s")
        print(f"{'#':>2} {'Timoshenko':>11} {'ROSS Hutch.':>11} {'diff':>9} {'ROSS Cowper':>11} {'diff':>9} "
              f"{'Euler-B.':>11} {'EB / Timo.':>10}")
        rows = zip(ours["timoshenko"][k], ross["hutchinson"][k], ross["cowper"][k], ours["euler-bernoulli"][k])
        for i, (t, h, c, e) in enumerate(rows):
            print(f"{i + 1:>2} {t:>11.3f} {h:>11.3f} {t / h - 1:>9.2e} {c:>11.3f} {t / c - 1:>9.2e} "
                  f"{e:>11.3f} {e / t - 1:>10.2e}")


if __name__ == "__main__":
    main()
