"""`rotorsweep waterfall`: the signal it reads, its file and bad options."""

from pathlib import Path

import h5py
import numpy as np
import pytest

from rotors import A1, peak, ramp, runner, whirl
from rotorsweep.errors import CaseError
from rotorsweep.files.h5io import atomic_h5, string_attr
from rotorsweep.files.results import RunWriter
from rotorsweep.simulation.waterfall import (
    read_signal,
    read_waterfall,
    waterfall_from_run,
)
from rotorsweep.ui import cli


def synthetic_run(path: Path, nodes: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """A run file (the layout of `rotorsweep run`) whose node 2 whirls with :func:`whirl`; returns t, signal."""
    t, speed, angle = ramp(duration=2.0)
    z = whirl(t, angle)
    response = np.zeros((t.size, nodes), dtype=complex)
    response[:, 1] = z
    with atomic_h5(path) as f:
        string_attr(f, "case", 'title = "synthetic"\n')
        writer = RunWriter(f, np.linspace(0.0, 1.0, nodes), t.size, n_bearings=2)
        zeros = np.zeros(t.size)
        writer.append(t, {
            "spin/angle": angle, "spin/speed": speed, "response/u": response.real, "response/v": response.imag,
            "response/phi": np.zeros((t.size, nodes)), "response/theta": np.zeros((t.size, nodes)),
            "bearing/force_x": np.zeros((t.size, 2)), "bearing/force_y": np.zeros((t.size, 2)),
            "spin/drive_torque": zeros, "spin/load_torque": zeros,
            **{f"energy/{name}": zeros for name in ("kinetic", "potential", "drive_work", "load_work", "dissipated")},
        })
    return t, z


def test_read_signal_selects_the_node_and_dof(tmp_path):
    path = tmp_path / "run.h5"
    t, z = synthetic_run(path)
    time, _, signal = read_signal(path, 2, "whirl")
    np.testing.assert_array_equal(time, t)
    np.testing.assert_allclose(signal, z)
    np.testing.assert_allclose(read_signal(path, 2, "v")[2], z.imag)
    with pytest.raises(CaseError, match=r"^node 4: the run has nodes 1\.\.3"):
        read_signal(path, 4, "u")


def test_cli_writes_a_waterfall_file_with_units(tmp_path):
    run, out = tmp_path / "run.h5", tmp_path / "wf.h5"
    synthetic_run(run)
    result = runner.invoke(cli.app, ["waterfall", str(run), "--node", "2", "--bands", "8", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert not out.with_name("wf.h5.part").exists()
    with h5py.File(out, "r") as f:
        assert f.attrs["kind"] == "waterfall" and f.attrs["dof"] == "whirl" and f.attrs["node"] == 2
        assert f.attrs["case"] == 'title = "synthetic"\n'
        assert {name: f[name].attrs["units"] for name in ("speed", "frequency", "amplitude")} == {
            "speed": "rad/s", "frequency": "rad/s", "amplitude": "m"
        }
    stored, computed = read_waterfall(out), waterfall_from_run(run, node=2, bands=8)
    np.testing.assert_array_equal(stored.amplitude, computed.amplitude)
    np.testing.assert_array_equal(stored.frequency, computed.frequency)
    assert peak(stored, 4, stored.speed[4])[1] == pytest.approx(A1, rel=0.05)


@pytest.mark.parametrize(
    "args, fragments",
    [
        (["--node", "7"], ["--node 7", "1..3"]),
        (["--node", "0"], ["--node 0", "1..3"]),
        (["--dof", "w"], ["--dof 'w'", "whirl, u, v, phi, theta"]),
        (["--bands", "0"], ["--bands 0"]),
    ],
)
def test_cli_rejects_bad_options_with_exit_2(tmp_path, args, fragments):
    run = tmp_path / "run.h5"
    synthetic_run(run)
    result = runner.invoke(cli.app, ["waterfall", str(run), *args, "-o", str(tmp_path / "wf.h5")])
    assert result.exit_code == cli.EXIT_INVALID
    assert all(fragment in result.stderr for fragment in fragments), result.stderr
    assert not (tmp_path / "wf.h5").exists()


def test_cli_rejects_a_file_that_is_not_a_run(tmp_path):
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f.attrs["kind"] = "modes"
    assert "not a rotorsweep run file: it is a 'modes' file" in runner.invoke(cli.app, ["waterfall", str(other)]).stderr
    missing = runner.invoke(cli.app, ["waterfall", str(tmp_path / "none.h5")])
    assert missing.exit_code == cli.EXIT_INVALID and "no such file" in missing.stderr
