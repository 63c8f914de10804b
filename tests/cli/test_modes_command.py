"""`rotorsweep modes`: the modes file, its reader and the command."""

import json
import tomllib

import h5py
import numpy as np
import pytest
import tomli_w
import xarray as xr
from typer.testing import CliRunner

from rotors import PAPER_CASE as PAPER
from rotors import TABLE3
from rotorsweep.analysis import modal
from rotorsweep.files.modes_io import read_modes, write_modes
from rotorsweep.rotor.case import case_from_dict, case_to_dict, load_case
from rotorsweep.rotor.model import build_model
from rotorsweep.ui import cli

# --- file and command ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def paper_result():
    case = load_case(PAPER)
    return case, modal.modal_analysis(build_model(case), 3000.0, 13, 8)


def test_modes_file_round_trips_with_units_and_case(tmp_path, paper_result):
    case, result = paper_result
    path = tmp_path / "modes.h5"
    write_modes(path, case, result)
    back = read_modes(path)
    for name in ("z", "natural_frequencies", "natural_mode_shape"):
        np.testing.assert_array_equal(getattr(back, name), getattr(result, name))
    for part in ("campbell", "critical_speeds"):
        for name, value in vars(getattr(result, part)).items():
            np.testing.assert_array_equal(getattr(getattr(back, part), name), value)
    with h5py.File(path) as f:
        assert f.attrs["kind"] == "modes"
        assert case_from_dict(tomllib.loads(f.attrs["case"])) == case
        datasets = []
        f.visititems(lambda name, obj: datasets.append(obj) if isinstance(obj, h5py.Dataset) else None)
        assert len(datasets) == 24  # critical_speeds/forward_content and /excited among them
        assert [d.name for d in datasets if "units" not in d.attrs] == []
        np.testing.assert_array_equal(f["critical_speeds/forward"], result.critical_speeds.forward)
        np.testing.assert_array_equal(f["critical_speeds/excited"], result.critical_speeds.whirl > 0)  # isotropic
        assert f["campbell/mode_shape_real"].shape == (13, 8, 11, 4)
    campbell = xr.open_dataset(path, engine="h5netcdf", group="campbell")
    assert campbell["frequency"].dims == ("speed", "mode")
    assert campbell["frequency"].attrs["units"] == "rad/s"
    campbell.close()


def test_reader_refuses_other_files(tmp_path):
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as f:
        f.attrs["kind"] = "run"
    with pytest.raises(ValueError, match="not a rotorsweep modes file"):
        read_modes(path)


def test_modes_command_json_and_table(tmp_path):
    runner = CliRunner()
    out = tmp_path / "m.h5"
    result = runner.invoke(cli.app, ["modes", str(PAPER), "-o", str(out), "--json", "--set", "modes.speeds=5"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert set(summary) == {"natural_frequencies", "critical_speeds", "instability_onset_speed", "instability"}
    assert summary["instability_onset_speed"] is None  # the paper rotor is stable up to modes.max_speed
    assert set(summary["critical_speeds"]) == {"forward", "backward", "excited"}
    assert summary["critical_speeds"]["excited"] == summary["critical_speeds"]["forward"]  # isotropic
    np.testing.assert_allclose(summary["natural_frequencies"][::2], TABLE3, rtol=2e-3)
    assert summary["critical_speeds"]["forward"] == sorted(summary["critical_speeds"]["forward"])
    assert read_modes(out).campbell.speed.size == 5
    table = runner.invoke(cli.app, ["modes", str(PAPER), "-o", str(out), "--set", "modes.speeds=3"])
    assert table.exit_code == 0, table.output
    assert "forward" in table.stdout and "backward" in table.stdout and "(rad/s)" in table.stdout


def test_modes_command_bad_case_exits_2_without_a_file(tmp_path):
    data = case_to_dict(load_case(PAPER))
    data["bearing"][0]["kxx"] = -1.0
    bad = tmp_path / "bad.toml"
    bad.write_text(tomli_w.dumps(data), encoding="utf-8")
    out = tmp_path / "m.h5"
    result = CliRunner().invoke(cli.app, ["modes", str(bad), "-o", str(out)])
    assert result.exit_code == cli.EXIT_INVALID
    assert "bearing.0.kxx" in result.stderr
    too_many = CliRunner().invoke(cli.app, ["modes", str(PAPER), "-o", str(out), "--set", "modes.count=1000"])
    assert too_many.exit_code == cli.EXIT_INVALID
    assert not out.exists() and not list(tmp_path.glob("*.part"))
