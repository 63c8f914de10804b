"""`rotorsweep run`: the result file layout, the JSON report, bad input, interrupts and solver failures."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import tomllib
from pathlib import Path

import h5py
import numpy as np
import pytest
import tomli_w
import xarray as xr
from processes import integrating, wait_for
from typer.testing import CliRunner

from rotors import PAPER_CASE as PAPER
from rotorsweep.analysis.transient import RunupProblem
from rotorsweep.rotor.case import case_from_dict, load_case
from rotorsweep.rotor.model import build_model
from rotorsweep.simulation.runup import run_case
from rotorsweep.ui import cli

# --- 8. result files and the CLI -----------------------------------------------------------------


def small_case(jeffcott_class, duration=2.0):
    rotor = jeffcott_class(zeta=0.05, unbalance_mass=0.01, eccentricity=0.01)
    # 0.25 s chunks: the interrupt and failure tests need several chunks within 2 s
    return rotor.case({"kind": "torque", "torque": 0.05, "initial_speed": 20.0}, {"duration": duration, "chunk": 0.25})


def test_result_file_layout(tmp_path, jeffcott):
    """xarray opens the groups with dims (time, node); every dataset has units; root attributes."""
    case = case_from_dict(small_case(jeffcott))
    summary = run_case(case, tmp_path / "run.h5")
    path = tmp_path / "run.h5"
    assert summary.outcome == "passed" and path.is_file() and not (tmp_path / "run.h5.part").exists()
    response = xr.open_dataset(path, engine="h5netcdf", group="response")
    assert response["u"].dims == ("time", "node")
    assert set(response.data_vars) >= {"u", "v", "phi", "theta"}
    assert response.sizes["node"] == build_model(case).mesh.n_nodes
    assert response.sizes["time"] == round(case.run.duration * case.run.output_rate) + 1
    with xr.open_dataset(path, engine="h5netcdf") as root:  # the coordinates live at the root
        np.testing.assert_array_equal(root["node"].values, np.arange(1, response.sizes["node"] + 1))
        np.testing.assert_allclose(root["time"].values, np.arange(response.sizes["time"]) / case.run.output_rate)
        assert root["time"].attrs["units"] == "s"
        tree = xr.open_datatree(path, engine="h5netcdf", phony_dims="sort")  # ... a DataTree passes them down
        np.testing.assert_array_equal(tree["response"]["time"].values, root["time"].values)
        tree.close()
    assert response["u"].attrs["units"] == "m" and response["theta"].attrs["units"] == "rad"
    spin = xr.open_dataset(path, engine="h5netcdf", group="spin")
    energy = xr.open_dataset(path, engine="h5netcdf", group="energy")
    assert spin["speed"].dims == ("time",) and spin["speed"].attrs["units"] == "rad/s"
    assert set(energy.data_vars) == {"kinetic", "potential", "drive_work", "load_work", "dissipated"}
    assert all(energy[name].attrs["units"] == "J" for name in energy.data_vars)
    bearing = xr.open_dataset(path, engine="h5netcdf", group="bearing")
    assert bearing["force_x"].dims == ("time", "bearing_number") and bearing["force_y"].attrs["units"] == "N"
    verdict = xr.open_dataset(path, engine="h5netcdf", group="verdict")
    assert verdict["peak_bearing_load"].dims == ("passage",) and verdict["peak_bearing_load"].attrs["units"] == "N"
    np.testing.assert_array_equal(verdict["passage"].values, np.arange(1, verdict.sizes["passage"] + 1))
    np.testing.assert_array_equal(verdict["direction"].values, 1)
    for ds in (response, spin, energy, bearing, verdict):
        ds.close()
    missing = []
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: missing.append(name)
                     if isinstance(obj, h5py.Dataset) and "units" not in obj.attrs else None)
        assert not missing, missing
        for key in ("rotorsweep_version", "case", "outcome", "completeness"):
            assert key in f.attrs
        assert f.attrs["outcome"] == "passed"
        assert case_from_dict(tomllib.loads(f.attrs["case"])) == case


def write_case(path: Path, case: dict) -> Path:
    path.write_text(tomli_w.dumps(case), encoding="utf-8")
    return path


def test_cli_json_report(tmp_path, jeffcott):
    case_file = write_case(tmp_path / "case.toml", small_case(jeffcott))
    out = tmp_path / "out.h5"
    result = CliRunner().invoke(cli.app, ["run", str(case_file), "-o", str(out), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert {"outcome", "final_speed", "criticals", "captured"} <= set(report)
    assert report["outcome"] == "passed" and report["captured"] is None
    assert len(report["criticals"]) == 1
    critical = report["criticals"][0]
    assert set(critical) == {"index", "direction", "speed", "whirl", "crossing", "passed", "passage_time",
                             "peak_amplitude", "peak_node", "peak_speed", "peak_bearing_load", "peak_bearing"}
    assert critical["whirl"] == "forward"
    assert critical["index"] == 1 and critical["passed"] is True and critical["peak_node"] in (1, 2, 3)
    assert critical["peak_bearing"] in (1, 2) and report["stop_time"] is None
    with h5py.File(out, "r") as f:
        assert report["final_speed"] == pytest.approx(float(f["spin/speed"][-1]))
        assert critical["peak_amplitude"] == pytest.approx(float(f["verdict/peak_amplitude"][0]))
        loads = np.hypot(f["bearing/force_x"][()], f["bearing/force_y"][()])
        assert critical["peak_bearing_load"] == pytest.approx(float(f["verdict/peak_bearing_load"][0]))
        assert critical["peak_bearing_load"] <= loads.max() * (1 + 1e-12)


def rotorsweep_command() -> list[str]:
    """The installed console script next to this interpreter (or on PATH)."""
    script = Path(sys.executable).with_name("rotorsweep")
    if script.exists():
        return [str(script)]
    import shutil

    found = shutil.which("rotorsweep")
    assert found, "the rotorsweep console script is not installed"
    return [found]


def test_cli_bad_input_exits_2_without_file_or_traceback(tmp_path, jeffcott):
    case_file = write_case(tmp_path / "case.toml", small_case(jeffcott))
    out = tmp_path / "bad.h5"
    proc = subprocess.run(
        [*rotorsweep_command(), "run", str(case_file), "-o", str(out), "--set", "run.duration=-1"],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 2
    assert "run.duration" in proc.stderr and "Traceback" not in proc.stderr + proc.stdout
    assert not out.exists() and not out.with_name(out.name + ".part").exists()


# --- 9. interrupt and solver failure -------------------------------------------------------------


@pytest.mark.slow
def test_sigint_leaves_a_complete_interrupted_file(tmp_path):
    """SIGINT to a running `rotorsweep run` (60 s paper case): exit 130, a readable file, outcome interrupted."""
    first_sample = tmp_path / "first.h5"  # the same run ended after its first sample (warms numba's cache too)
    run_case(load_case(PAPER, ["run.duration=0.0005"]), first_sample)
    out = tmp_path / "long.h5"
    part = out.with_name(out.name + ".part")
    integrating_now = integrating(part, first_sample)
    proc = subprocess.Popen(
        [*rotorsweep_command(), "run", str(PAPER), "-o", str(out), "--quiet", "--set", "run.duration=60"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        wait_for(lambda: integrating_now() or proc.poll() is not None, "the run to integrate")
        assert proc.poll() is None, "the run ended before it could be interrupted"
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert out.is_file() and not part.exists()
    with h5py.File(out, "r") as f:
        assert f.attrs["outcome"] == "interrupted"
        assert "interrupt" in f.attrs["message"]
        assert 0 < f["time"][-1] < 60
        assert f["spin/speed"].shape == f["time"].shape
    with xr.open_dataset(out, engine="h5netcdf", group="response") as response:
        assert response.sizes["time"] > 1


def test_interrupt_during_a_file_append_still_leaves_a_file(tmp_path, jeffcott, monkeypatch):
    """The SIGINT of the test above, delivered at the one unlucky moment: between two dataset resizes."""
    from rotorsweep.files import results

    original, calls = results.RunWriter.append, []

    def interrupted_append(self, t, values):
        calls.append(t.size)
        if len(calls) == 3:
            self.f["time"].resize((self.samples + t.size,))  # append's first statement has run ...
            raise KeyboardInterrupt  # ... when the signal arrives
        original(self, t, values)

    monkeypatch.setattr(results.RunWriter, "append", interrupted_append)
    with pytest.raises(KeyboardInterrupt):
        run_case(case_from_dict(small_case(jeffcott)), tmp_path / "run.h5")
    with h5py.File(tmp_path / "run.h5", "r") as f:
        assert f.attrs["outcome"] == "interrupted"


@pytest.fixture
def nan_after_half_a_second(monkeypatch):
    """The right-hand side returns NaN for t > 0.5 s: the integrator cannot continue."""
    original = RunupProblem.rhs

    def failing(self, motion, tripped):
        rhs = original(self, motion, tripped)
        if self.dynamics.size == 0:  # the rigid rotor of the nominal speed
            return rhs
        return lambda t, y: np.full_like(y, np.nan) if t > 0.5 else rhs(t, y)

    monkeypatch.setattr(RunupProblem, "rhs", failing)


def test_solver_failure_gives_outcome_failed_and_a_file(tmp_path, jeffcott, nan_after_half_a_second):
    summary = run_case(case_from_dict(small_case(jeffcott)), tmp_path / "fail.h5")
    assert summary.outcome == "failed"
    assert "solver failed" in summary.message
    with h5py.File(tmp_path / "fail.h5", "r") as f:
        assert f.attrs["outcome"] == "failed" and f.attrs["message"] == summary.message
        assert 0.25 <= f["time"][-1] <= 0.5


def test_cli_solver_failure_exits_3_with_a_readable_file(tmp_path, jeffcott, nan_after_half_a_second):
    case_file = write_case(tmp_path / "case.toml", small_case(jeffcott))
    out = tmp_path / "fail.h5"
    result = CliRunner().invoke(cli.app, ["run", str(case_file), "-o", str(out), "--quiet"])
    assert result.exit_code == 3
    assert "solver failed" in result.stderr
    with xr.open_dataset(out, engine="h5netcdf", group="spin") as spin:
        assert spin.sizes["time"] > 1
    with h5py.File(out, "r") as f:
        assert f.attrs["outcome"] == "failed"
