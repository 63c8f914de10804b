"""Guards before `run` and `modes`: the RAM, disk and effort estimates and the checks of the values."""

import pytest

from rotors import PAPER_CASE as PAPER
from rotors import paper
from rotorsweep.errors import TooLarge
from rotorsweep.rotor.case import load_case
from rotorsweep.simulation import guards
from rotorsweep.ui import cli

GB = 1e9


WHERE = {"RAM": "available", "disk": "free in /data"}


def run_excess(*overrides: str, ram: float = 16 * GB, disk: float = 100 * GB) -> str | None:
    case = paper(*overrides)
    return guards.excess(guards.run_needs(case, guards._nodes(case)), {"RAM": ram, "disk": disk}, WHERE)


def modes_excess(*overrides: str, ram: float = 16 * GB, disk: float = 100 * GB) -> str | None:
    case = paper(*overrides)
    return guards.excess(guards.modes_needs(case, guards._nodes(case)), {"RAM": ram, "disk": disk}, WHERE)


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


def test_3000_elements_do_not_fit_64_gb_but_fit_2_tb():
    """The modal basis' residual table (201 speeds of the dense dynamic stiffness, 1.2 TB here) is counted."""
    message = run_excess("shaft.elements=3000", ram=64 * GB)
    assert "shaft.elements = 3000 (12004 DOFs)" in message and "residual table" in message
    assert run_excess("shaft.elements=3000", ram=2000 * GB) is None


def test_a_result_file_larger_than_the_free_disk_is_refused():
    message = run_excess("run.output_rate=2e5", ram=1000 * GB, disk=1 * GB)
    assert "run.output_rate = 200000 samples/s" in message and "of disk, 1 GB free in /data" in message


def test_too_many_campbell_speeds_are_refused():
    message = modes_excess("modes.speeds=1000000")
    assert "modes.speeds = 1000000" in message and "GB of RAM" in message
    assert "shaft.elements = 3000" in modes_excess("shaft.elements=3000", ram=4 * GB)


def test_free_disk_of_an_output_in_a_new_folder(tmp_path):
    assert guards.free_disk(tmp_path / "a" / "b" / "run.h5") > 0


def test_size_text():
    assert [guards.size_text(x) for x in (512, 2.5e6, 16e9, 2e15)] == ["0.512 kB", "2.5 MB", "16 GB", "2 PB"]


def test_sections_are_checked_by_their_key():
    sections = "[{length = 1.0, radius = 0.02, elements = 4}, {length = 0.2, radius = 1e-9, elements = 2}]"
    case = load_case(PAPER, [f"shaft={{section = {sections}}}", "bearing.1.node=7"])
    assert guards.implausible(case).startswith("shaft.section.1.radius = 1e-09 m is not plausible")
    assert guards.implausible(paper()) is None


def test_a_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + PAPER.read_bytes())
    assert load_case(path) == load_case(PAPER)
