"""Guards before `run` and `modes`: oversized requests (RAM, disk), endless run-ups, implausible values,
and case files that are deeply nested or start with a byte-order mark."""

import subprocess
import sys
from pathlib import Path

import h5py
import pytest
from typer.testing import CliRunner

from rotorsweep import cli, guards
from rotorsweep.errors import TooLarge
from rotorsweep.case import load_case
from rotorsweep.plan import plan_run

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "cases" / "paper_table2.toml"
GB = 1e9
WHERE = {"RAM": "available", "disk": "free in /data"}
runner = CliRunner()


def paper(*overrides: str):
    return load_case(PAPER, list(overrides))


def run_excess(*overrides: str, ram: float = 16 * GB, disk: float = 100 * GB) -> str | None:
    case = paper(*overrides)
    return guards.excess(guards.run_needs(case, guards._nodes(case)), {"RAM": ram, "disk": disk}, WHERE)


def modes_excess(*overrides: str, ram: float = 16 * GB, disk: float = 100 * GB) -> str | None:
    case = paper(*overrides)
    return guards.excess(guards.modes_needs(case, guards._nodes(case)), {"RAM": ram, "disk": disk}, WHERE)


def invoke(*args: str):
    return runner.invoke(cli.app, [str(a) for a in args])


def assert_one_error_line(result, code: int, *fragments: str) -> None:
    assert result.exit_code == code, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert all(fragment in lines[0] for fragment in fragments), lines[0]


# --- size --------------------------------------------------------------------------------------


def test_the_paper_case_fits_a_small_machine():
    assert run_excess(ram=1 * GB, disk=1 * GB) is None
    assert modes_excess(ram=1 * GB, disk=1 * GB) is None


@pytest.mark.parametrize(
    "overrides, fragments",
    [
        (["run.duration=1e9"], ["run.duration = 1e+09 s", "2e+12 samples", "TB of disk"]),
        (["run.output_rate=1e9"], ["run.chunk = 1 s at run.output_rate = 1e+09 samples/s", "TB of RAM"]),
        (["run.output_rate=1e7"], ["run.output_rate = 1e+07 samples/s", "GB of RAM"]),
        (["shaft.elements=1000000"], ["shaft.elements = 1000000 (4000004 DOFs)", "PB of RAM"]),
    ],
)
def test_an_oversized_run_names_the_key_and_the_estimate(overrides, fragments):
    message = run_excess(*overrides)
    assert message is not None and all(f in message for f in fragments), message
    assert "force" not in message  # the refusal adds it, spelled by its caller
    assert TooLarge(message).spelled(cli.option) == f"{message}; pass --force to start anyway"
    assert str(TooLarge(message)) == f"{message}; pass force to start anyway"


def test_3000_elements_do_not_fit_4_gb_but_fit_64():
    assert "shaft.elements = 3000 (12004 DOFs)" in run_excess("shaft.elements=3000", ram=4 * GB)
    assert run_excess("shaft.elements=3000", ram=64 * GB) is None


def test_a_result_file_larger_than_the_free_disk_is_refused():
    message = run_excess("run.output_rate=2e5", ram=1000 * GB, disk=1 * GB)
    assert "run.output_rate = 200000 samples/s" in message and "of disk, 1 GB free in /data" in message


def test_the_disk_estimate_is_the_file_size(tmp_path):
    """The estimate of a run file (whole chunks of samples) is within 5 % of the file that `run` writes."""
    case = paper("run.duration=0.5")
    disk = [n for n in guards.run_needs(case, guards._nodes(case)) if n.resource == "disk"]
    assert invoke("run", PAPER, "--set", "run.duration=0.5", "-o", tmp_path / "r.h5", "-q").exit_code == 0
    assert disk[0].size == pytest.approx((tmp_path / "r.h5").stat().st_size, rel=0.05)


def test_too_many_campbell_speeds_are_refused():
    message = modes_excess("modes.speeds=1000000")
    assert "modes.speeds = 1000000" in message and "GB of RAM" in message
    assert "shaft.elements = 3000" in modes_excess("shaft.elements=3000", ram=4 * GB)


def test_cli_refuses_an_oversized_run_and_modes_in_one_line(tmp_path):
    out = tmp_path / "run.h5"
    assert_one_error_line(invoke("run", PAPER, "--set", "run.duration=1e9", "-o", out), 2, "run.duration", "disk")
    assert_one_error_line(invoke("modes", PAPER, "--set", "modes.speeds=1000000", "-o", out), 2, "modes.speeds")
    assert not out.exists()


def test_free_memory_obeys_an_address_space_limit():
    code = ("import resource; resource.setrlimit(resource.RLIMIT_AS, (4 * 10**9, resource.RLIM_INFINITY)); "
            "from rotorsweep.guards import free_memory; print(free_memory())")
    free = float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout)
    assert 0 < free < 4e9


def test_free_disk_of_an_output_in_a_new_folder(tmp_path):
    assert guards.free_disk(tmp_path / "a" / "b" / "run.h5") > 0


def test_size_text():
    assert [guards.size_text(x) for x in (512, 2.5e6, 16e9, 2e15)] == ["0.512 kB", "2.5 MB", "16 GB", "2 PB"]


# --- integration effort ------------------------------------------------------------------------


def test_the_step_estimate_is_near_the_steps_taken(tmp_path):
    """DOP853 takes 12 right-hand-side calls per step; the estimate is within a factor 1.5 of the steps."""
    out = tmp_path / "r.h5"
    assert invoke("run", PAPER, "--set", "run.duration=2", "--set", "drive.initial_speed=500", "-o", out, "-q").exit_code == 0
    with h5py.File(out) as f:
        steps = f.attrs["nfev"] / 12
    estimate = guards.run_effort(plan_run(paper("run.duration=2", "drive.initial_speed=500"))).steps
    assert steps / 1.5 < estimate < steps * 1.5, (estimate, steps)


@pytest.mark.parametrize(
    "overrides, fragment",
    [
        (["drive.torque=1e9"], "spin revolutions in run.duration = 30 s"),
        (["drive.initial_speed=1e9"], "spin revolutions"),
        (["bearing.0.cxx=1e12"], "e+12 1/s, from the bearing stiffness or damping"),
        (["bearing.0.cxx=1e12"], 'use run.method = "full"'),
    ],
)
def test_an_endless_run_fails_fast_with_exit_3(tmp_path, overrides, fragment):
    args = [a for o in overrides for a in ("--set", o)]
    out = tmp_path / "run.h5"
    assert_one_error_line(invoke("run", PAPER, *args, "-o", out), 3, "integration steps, more than 1e+07", fragment)
    assert not out.exists()


def test_force_skips_the_size_and_effort_guards(tmp_path, monkeypatch):
    monkeypatch.setattr(guards, "MAX_STEPS", 1.0)
    short = ["--set", "run.duration=0.1", "-o", tmp_path / "run.h5", "-q"]
    assert_one_error_line(invoke("run", PAPER, *short), 3, "more than 1e+00")
    assert invoke("run", PAPER, *short, "--force").exit_code == 0


# --- plausibility ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "override, fragment",
    [
        ("material.youngs_modulus=1e-300", "material.youngs_modulus = 1e-300 Pa is not plausible: expected 1000 to"),
        ("material.density=1e-300", "material.density = 1e-300 kg/m^3"),
        ("shaft.length=1e-300", "shaft.length = 1e-300 m"),
        ("shaft.radius=1e300", "shaft.radius = 1e+300 m"),
        ("bearing.1.kxx=1e300", "bearing.1.kxx = 1e+300 N/m"),
        ("bearing.0.cxy=-1e300", "bearing.0.cxy = -1e+300 N s/m"),
    ],
)
@pytest.mark.parametrize("command", ["run", "modes"])
def test_implausible_values_are_one_line_with_exit_2(tmp_path, command, override, fragment):
    assert_one_error_line(invoke(command, PAPER, "--set", override, "-o", tmp_path / "x.h5"), 2, fragment)


def test_sections_are_checked_by_their_key():
    sections = "[{length = 1.0, radius = 0.02, elements = 4}, {length = 0.2, radius = 1e-9, elements = 2}]"
    case = load_case(PAPER, [f"shaft={{section = {sections}}}", "bearing.1.node=7"])
    assert guards.implausible(case).startswith("shaft.section.1.radius = 1e-09 m is not plausible")
    assert guards.implausible(paper()) is None


def test_an_unbalance_heavier_than_a_tenth_of_the_rotor_is_refused(tmp_path):
    result = invoke("run", PAPER, "--set", "shaft.length=1e-3", "--set", "bearing.1.node=2", "-o", tmp_path / "x.h5")
    assert_one_error_line(result, 2, "unbalance.0.mass = 0.003 kg is", "x the rotor's mass")
    assert guards.unbalance_problem(paper("unbalance.0.mass=0.6")) is None


# --- case files --------------------------------------------------------------------------------


@pytest.mark.parametrize("nesting", ["[" * 5000 + "]" * 5000, "{a = " * 5000 + "1" + "}" * 5000])
def test_deeply_nested_toml_is_one_line(tmp_path, nesting):
    path = tmp_path / "deep.toml"
    path.write_text(f"x = {nesting}\n")
    assert_one_error_line(invoke("check", path), 2, "deep.toml: invalid TOML: arrays or tables nested too deeply")


def test_a_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + PAPER.read_bytes())
    assert load_case(path) == load_case(PAPER)
