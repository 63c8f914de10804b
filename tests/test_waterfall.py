"""Waterfall spectra against known synthetic orders, the waterfall file and `rotorsweep waterfall`."""

from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from rotorsweep import cli
from rotorsweep.errors import CaseError
from rotorsweep.h5io import atomic_h5, string_attr
from rotorsweep.results import RunWriter
from rotorsweep.waterfall import (
    amplitude_spectrum,
    band_windows,
    read_signal,
    read_waterfall,
    waterfall,
    waterfall_from_run,
)

RATE = 2000.0  # samples/s
A1, A2, AN = 1e-4, 3e-5, 2e-5  # m: 1X forward, 2X backward, fixed-frequency forward whirl
NATURAL = 1500.0  # rad/s, above every 1X and 2X of the ramp
runner = CliRunner()


def ramp(duration=4.0, start=200.0, acceleration=100.0):
    """Time (s), spin speed (rad/s) and spin angle (rad) of a linear run-up."""
    t = np.arange(0.0, duration, 1 / RATE)
    return t, start + acceleration * t, start * t + 0.5 * acceleration * t**2


def whirl(t, angle):
    """Forward 1X, backward 2X and a forward component at a fixed natural frequency (m)."""
    return A1 * np.exp(1j * angle) + A2 * np.exp(-2j * angle) + AN * np.exp(1j * NATURAL * t)


def peak(result, band, target):
    """Frequency offset (bins) and amplitude of the largest bin within 3 bins of ``target`` (rad/s)."""
    step = result.frequency[1] - result.frequency[0]
    near = np.flatnonzero(np.abs(result.frequency - target) <= 3 * step)
    best = near[np.argmax(result.amplitude[band, near])]
    return (result.frequency[best] - target) / step, result.amplitude[band, best]


def test_whirl_waterfall_shows_each_order_at_its_frequency_and_amplitude():
    t, speed, angle = ramp()
    result = waterfall(t, speed, whirl(t, angle), bands=40)
    assert result.speed.size == 40 and result.amplitude.shape == (40, result.frequency.size)
    np.testing.assert_allclose(result.speed, 205.0 + 10.0 * np.arange(40), rtol=1e-4)
    assert result.frequency.min() < -2 * speed.max() and np.all(np.diff(result.frequency) > 0)
    for band, centre in enumerate(result.speed):
        for target, amplitude in ((centre, A1), (-2 * centre, A2), (NATURAL, AN)):
            offset, found = peak(result, band, target)
            assert abs(offset) <= 1.0, (centre, target, offset)
            assert found == pytest.approx(amplitude, rel=0.03), (centre, target)
        # backward 1X and forward 2X are absent: the whirl directions are separated
        assert peak(result, band, -centre)[1] < 0.01 * A1
        assert peak(result, band, 2 * centre)[1] < 0.01 * A1


def test_real_dof_waterfall_is_one_sided_with_amplitude_correct_orders():
    t, speed, angle = ramp()
    u = A1 * np.cos(angle) + A2 * np.cos(2 * angle)
    result = waterfall(t, speed, u, bands=20)
    assert result.frequency[0] == 0.0 and np.all(result.frequency >= 0)
    for band, centre in enumerate(result.speed):
        assert peak(result, band, centre)[1] == pytest.approx(A1, rel=0.03)
        assert peak(result, band, 2 * centre)[1] == pytest.approx(A2, rel=0.03)


def test_spectrum_of_on_bin_sinusoids_and_constants_is_exact():
    n = 256
    k = np.arange(n)
    two_sided = amplitude_spectrum(2.5 * np.exp(2j * np.pi * 32 * k / 256), 1024)
    assert two_sided[512 + 128] == pytest.approx(2.5, rel=1e-12)  # fftshift: bin 128 of 1024 at index 640
    one_sided = amplitude_spectrum(0.7 + 1.5 * np.cos(2 * np.pi * 32 * k / 256), 1024)
    assert one_sided[0] == pytest.approx(0.7, rel=1e-3)
    assert one_sided[128] == pytest.approx(1.5, rel=1e-3)


def test_windows_cover_their_band_and_enough_revolutions():
    t, speed, _ = ramp(duration=2.0, start=0.0, acceleration=200.0)
    edges = np.linspace(0.0, speed.max(), 21)
    centres, starts, stops = band_windows(t, speed, edges, revolutions=5.0)
    np.testing.assert_allclose(centres, 0.5 * (edges[:-1] + edges[1:]))
    covered = t[stops - 1] - t[starts]
    assert np.all(covered >= np.minimum(5 * 2 * np.pi / centres, t[-1]) - 2 / RATE)
    for lo, hi, a, b in zip(edges[:-1], edges[1:], starts, stops):
        assert speed[a] <= lo + 200.0 / RATE and speed[b - 1] >= hi - 200.0 / RATE


def test_a_constant_speed_record_is_one_band():
    t = np.arange(0.0, 1.0, 1 / RATE)
    result = waterfall(t, np.full(t.size, 300.0), A1 * np.exp(300j * t), bands=10)
    assert result.speed.tolist() == [300.0]
    assert peak(result, 0, 300.0)[1] == pytest.approx(A1, rel=0.01)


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
