"""`rotorsweep boundary`: the torque threshold of a balanced rotor, validation, the quasi-static start."""

import csv
import tomllib

import h5py
import numpy as np
import pytest
import tomli_w

from rotors import runner
from rotorsweep.analysis.modal import critical_speeds
from rotorsweep.rotor.case import case_from_dict
from rotorsweep.rotor.model import build_model
from rotorsweep.studies.boundary import (
    bisection_steps,
)
from rotorsweep.ui import cli

# --- a real boundary with a threshold known from physics ---------------------------------------


BAND = 0.15  # the default verdict.band


DURATION = 0.2  # s


def balanced_rotor() -> dict:
    """The paper's shaft on 4 elements with no unbalance, under a constant drive torque.

    With nothing to excite it the shaft stays straight, so the spin is the rigid rotor's,
    ``w0 + T t / J``: it passes the 1st critical ``w1`` iff ``w0 + T D / J >= w1 (1 + band)``,
    i.e. iff the torque is at least ``J (w1 (1 + band) - w0) / D``.
    """
    bearings = [{"node": n, "kxx": 1e5, "kyy": 1e5, "cxx": 20.0, "cyy": 20.0} for n in (1, 5)]
    return {
        "material": {"density": 2700.0, "youngs_modulus": 70e9},
        "shaft": {"length": 1.2, "radius": 0.025, "elements": 4},
        "bearing": bearings,
        "drive": {"kind": "torque"},
        "verdict": {"band": BAND},
        "run": {"duration": DURATION, "output_rate": 200.0},
    }


@pytest.mark.slow
def test_boundary_finds_the_torque_threshold_of_a_balanced_rotor(tmp_path):
    data = balanced_rotor()
    case_file = tmp_path / "balanced.toml"
    case_file.write_text(tomli_w.dumps(data), encoding="utf-8")
    model = build_model(case_from_dict(data))
    inertia, first = model.polar_inertia, critical_speeds(model, 400.0).forward[0]
    initial = np.array([0.0, 20.0, 40.0, 60.0, 100.0])  # rad/s
    expected = inertia * (first * (1 + BAND) - initial) / DURATION  # N m
    low, high, tol = (float(f * expected[0]) for f in (0.6, 1.2, 0.01))
    assert expected[-1] < low < expected[-2]  # the last value's bracket is invalid: its low end passes
    out = tmp_path / "boundary"
    args = [
        "boundary", case_file, "--critical", "1", "--vary", "drive.initial_speed=" + ",".join(map(str, initial)),
        "--search", f"drive.torque={low!r}:{high!r}", "--tol", repr(tol), "-o", out, "--jobs", "2",
    ]
    result = runner.invoke(cli.app, [str(a) for a in args])
    assert result.exit_code == 0, result.output
    assert "invalid bracket: the low end" in result.stdout
    steps = bisection_steps(high - low, tol)
    assert f"ran {4 * (2 + steps) + 2} runs, reused 0" in result.stdout

    with h5py.File(out / "boundary.h5", "r") as f:
        assert f.attrs["kind"] == "boundary" and f.attrs["critical"] == 1
        assert (f.attrs["vary_key"], f.attrs["search_key"]) == ("drive.initial_speed", "drive.torque")
        assert f.attrs["tolerance"] == tol
        assert case_from_dict(tomllib.loads(f.attrs["case"])) == case_from_dict(data)
        assert {f[name].attrs["units"] for name in ("threshold", "bracket_low", "bracket_high")} == {"N m"}
        assert f["vary"].attrs["units"] == "rad/s"
        np.testing.assert_array_equal(f["vary"][()], initial)
        threshold, bracket_low, bracket_high = (f[name][()] for name in ("threshold", "bracket_low", "bracket_high"))
        linear, cubic = f["fit/linear"][()], f["fit/cubic"][()]
    assert np.isnan(threshold[-1]) and np.isnan(bracket_low[-1]) and np.isnan(bracket_high[-1])
    assert np.all(bracket_low[:-1] < expected[:-1]) and np.all(expected[:-1] <= bracket_high[:-1])
    assert np.all(bracket_high[:-1] - bracket_low[:-1] <= tol)
    np.testing.assert_array_equal(threshold[:-1], bracket_high[:-1])
    assert linear.shape == (2,) and cubic.shape == (4,)
    # the truth is linear in w0 with slope -J/D; each threshold lies within [0, tol] above it, which
    # moves a least-squares slope over w0 = 0, 20, 40, 60 rad/s by at most 0.02 tol per rad/s
    assert linear[0] == pytest.approx(-inertia / DURATION, abs=0.025 * tol)
    np.testing.assert_allclose(np.polyval(cubic, initial[:-1]), threshold[:-1], atol=1e-9 * expected[0])

    with (out / "boundary.csv").open(encoding="utf-8") as f:
        lines = f.read().splitlines()
    assert lines[0].startswith("# rotorsweep boundary: smallest drive.torque (N m)")
    rows = list(csv.DictReader(line for line in lines if not line.startswith("#")))
    header = ["drive.initial_speed_rad_s", "threshold_N_m", "quasi_static_threshold_N_m", "bracket_low_N_m",
              "bracket_high_N_m", "status"]
    assert list(rows[0]) == header
    assert float(rows[0]["quasi_static_threshold_N_m"]) == 0.0  # a balanced rotor resists nothing
    assert [r["status"] for r in rows[:-1]] == ["ok"] * 4
    assert float(rows[0]["threshold_N_m"]) == threshold[0]

    again = runner.invoke(cli.app, [str(a) for a in args])
    assert again.exit_code == 0, again.output
    assert f"ran 0 runs, reused {4 * (2 + steps) + 2}" in again.stdout


def test_boundary_validates_before_running(tmp_path):
    case_file = tmp_path / "balanced.toml"
    case_file.write_text(tomli_w.dumps(balanced_rotor()), encoding="utf-8")
    out = tmp_path / "boundary"
    base = ["boundary", str(case_file), "--critical", "1", "-o", str(out)]
    for extra, fragment in [
        (["--vary", "drive.initial_speed=0,-5", "--search", "drive.torque=1:2"], "drive.initial_speed = -5"),
        (["--vary", "drive.initial_speed=0", "--search", "drive.initial_speed=1:2"], "also the --vary key"),
        (["--vary", "drive.kind=torque", "--search", "drive.torque=1:2"], "needs numbers"),
        (["--vary", "drive.initial_speed=0", "--search", "drive.torque=1:2", "--tol", "0"], "--tol 0.0"),
        (["--vary", "drive.initial_speed=0", "--search", "drive.torque=1:2", "--critical", "0"], "--critical 0"),
    ]:
        result = runner.invoke(cli.app, base + extra)
        assert result.exit_code == cli.EXIT_INVALID, result.output
        assert fragment in result.stderr
    assert not out.exists()


@pytest.mark.slow
def test_the_quasi_static_threshold_starts_the_bisection_and_bounds_the_transient_one(tmp_path, jeffcott):
    """The Sommerfeld rotor (order 2): the quasi-static threshold is the peak resistive torque
    ``max c W A(W)^2`` of the closed form; each bisection starts 1 % below it, and the finite-duration
    threshold lies above it and falls toward it as ``run.duration`` grows (a slower drive has longer to
    creep through)."""
    rotor = jeffcott(zeta=0.1, unbalance_mass=0.1, eccentricity=0.05, polar_inertia=0.001, diametral_inertia=0.0005)
    case_file = tmp_path / "jeffcott.toml"
    case_file.write_text(tomli_w.dumps(rotor.case({"kind": "torque", "torque": 0.01})), encoding="utf-8")
    peak = float(np.max(rotor.resistive_torque(np.linspace(1.0, 3 * rotor.omega, 20001))))
    out = tmp_path / "boundary"
    args = ["boundary", case_file, "--critical", "1", "--vary", "run.duration=4,10", "--search",
            f"drive.torque={0.5 * peak!r}:{3 * peak!r}", "--tol", repr(0.005 * peak), "-o", out, "--jobs", "2"]
    result = runner.invoke(cli.app, [str(a) for a in args])
    assert result.exit_code == 0, result.output
    with h5py.File(out / "boundary.h5", "r") as f:
        quasi, threshold = f["quasi_static_threshold"][()], f["threshold"][()]
        low = f["bracket_low"][()]
    print(f"measured: quasi-static {quasi} against the closed form {peak:.6g} N m; thresholds {threshold} N m")
    np.testing.assert_allclose(quasi, peak, rtol=1e-4)
    assert np.all(threshold > quasi) and threshold[1] < threshold[0]
    assert np.all(low >= 0.99 * quasi * (1 - 1e-12))  # no run below the quasi-static start
    assert "quasi-static" in result.stdout
