"""Sweep points: --vary parsing, grids, file names, units, and run_points' bookkeeping."""

from pathlib import Path

import pytest

from rotors import tiny_rotor
from rotorsweep.errors import CaseError
from rotorsweep.rotor.case import case_from_dict, key_unit
from rotorsweep.simulation.runup import run_case
from rotorsweep.studies import study, sweep

# --- study definition (no runs) ---------------------------------------------------------------


def test_vary_values_split_outside_toml_strings_arrays_and_tables():
    variation = study.parse_vary('k = 1, 2.5e-3 ,"a,b",[1, 2],{x = 1, y = [2, 3]},\'c,"d\'')
    assert variation.key == "k"
    assert variation.texts == ("1", "2.5e-3", '"a,b"', "[1, 2]", "{x = 1, y = [2, 3]}", "'c,\"d'")


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("unbalance.0.mass", "expected KEY=V1,V2,..."),
        ("=1,2", "expected KEY=V1,V2,..."),
        ("unbalance..mass=1", "expected KEY=V1,V2,..."),
        ("unbalance.0.mass=1,,2", "empty value"),
        ("unbalance.0.mass=", "empty value"),
    ],
)
def test_malformed_vary_is_rejected(text, fragment):
    with pytest.raises(CaseError, match=fragment):
        study.parse_vary(text)


def test_grid_varies_the_last_key_fastest_and_zip_takes_values_in_step():
    a, b = study.parse_vary("a=1,2"), study.parse_vary("b=x,y")
    assert sweep.assignments([a, b], zipped=False) == [
        (("a", "1"), ("b", "x")),
        (("a", "1"), ("b", "y")),
        (("a", "2"), ("b", "x")),
        (("a", "2"), ("b", "y")),
    ]
    assert sweep.assignments([a, b], zipped=True) == [(("a", "1"), ("b", "x")), (("a", "2"), ("b", "y"))]
    with pytest.raises(CaseError, match="a has 2, c has 3"):
        sweep.assignments([a, study.parse_vary("c=1,2,3")], zipped=True)
    with pytest.raises(CaseError, match="^vary a is given more than once; list all its values in one vary$"):
        sweep.assignments([a, study.parse_vary("a=3")], zipped=False)


def test_file_names_are_filesystem_safe_canonical_and_bounded():
    assert study.file_stem([("unbalance.0.mass", 6e-3)]) == "unbalance.0.mass=0.006"
    assert study.file_stem([("a", 1), ("title", "x/y z")]) == "a=1__title=x_y_z"
    long_a, long_b = study.file_stem([("title", "a" * 300)]), study.file_stem([("title", "a" * 301)])
    assert len(long_a) <= 200 and long_a != long_b


@pytest.mark.parametrize(
    ("key", "unit"),
    [
        ("unbalance.0.mass", "kg"),
        ("drive.acceleration", "rad/s^2"),
        ("drive.torque", "N m"),
        ("shaft.section.1.radius", "m"),
        ("bearing.0.cxx", "N s/m"),
        ("shaft.elements", "1"),
    ],
)
def test_key_units_come_from_the_schema(key, unit):
    assert key_unit(key) == unit


def test_column_names_carry_si_units():
    assert study.column_name("final_speed", "rad/s") == "final_speed_rad_s"
    assert study.column_name("drive.acceleration", "rad/s^2") == "drive.acceleration_rad_s2"
    assert study.column_name("drive.torque", "N m") == "drive.torque_N_m"
    assert study.column_name("shaft.elements", "1") == "shaft.elements"


class InlineRunner:
    """A Runner that 'runs' each task at once, as the row ``outcome`` gives it, in submission order."""

    def __init__(self, outcome, interrupt_after: int | None = None):
        self.outcome, self.interrupt_after = outcome, interrupt_after
        self.queue, self.submitted = [], []

    def submit(self, tag, fn, *args):
        assert fn is study.run_point and Path(args[1]).name == f"p{tag}.h5"
        self.queue.append(tag)
        self.submitted.append(tag)

    def completed(self):
        finished = 0
        while self.queue:
            if finished == self.interrupt_after:
                raise KeyboardInterrupt
            tag = self.queue.pop(0)
            finished += 1
            yield (tag, None, "worker died") if self.outcome(tag) is None else (tag, self.outcome(tag), None)

    def stop(self):
        while self.queue:
            yield self.queue.pop(0), study.Row("interrupted", study.NOT_STARTED), None


class Chain:
    """A Schedule that wants point k + 1 only once point k is recorded (as a bisection asks)."""

    def __init__(self, points: int, case):
        self.points, self.case = points, case
        self.rows, self.checkpoints = {}, 0

    def wanted(self):
        return [len(self.rows)] if len(self.rows) < self.points else []

    def point(self, tag):
        return study.Point((("k", tag),), self.case, f"p{tag}.h5")

    def record(self, tag, row):
        self.rows[tag] = row

    def remaining(self):
        return self.points - len(self.rows)

    def checkpoint(self):
        self.checkpoints += 1


def test_run_points_reuses_finished_files_submits_the_rest_and_reports_progress(tmp_path):
    case = case_from_dict(tiny_rotor())
    run_case(case, tmp_path / "p0.h5")  # point 0 finished in an earlier study
    runner, chain, progress = InlineRunner(lambda tag: study.Row("passed", file=f"p{tag}.h5")), Chain(4, case), []
    tally = study.run_points(chain, tmp_path, runner, lambda done, total: progress.append((done, total)))
    assert tally == study.Tally(ran=3, reused=1) and runner.submitted == [1, 2, 3]
    assert chain.rows[0].file == "p0.h5" and chain.rows[0].passages  # read back from its file
    assert progress == [(1, 4), (2, 4), (3, 4), (4, 4)] and chain.checkpoints == len(progress)

    failing = Chain(2, case)
    study.run_points(failing, tmp_path / "empty", InlineRunner(lambda tag: None))
    assert failing.rows[0] == study.Row("failed", "worker died")


def test_run_points_records_the_running_points_after_an_interrupt_then_raises(tmp_path):
    case = case_from_dict(tiny_rotor())

    class Parallel(Chain):
        def wanted(self):
            return [tag for tag in range(self.points) if tag not in self.rows]

    schedule = Parallel(3, case)
    runner = InlineRunner(lambda tag: study.Row("passed"), interrupt_after=1)
    with pytest.raises(KeyboardInterrupt):
        study.run_points(schedule, tmp_path, runner)
    assert [schedule.rows[tag].outcome for tag in range(3)] == ["passed", "interrupted", "interrupted"]


def test_a_study_reads_its_base_case_as_load_case_does(tmp_path):
    """A case file with a UTF-8 byte-order mark: the base case and its raw data both read (no TOMLDecodeError)."""
    from rotors import PAPER_CASE
    from rotorsweep.studies.study import read_base

    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + PAPER_CASE.read_bytes())
    base, raw = read_base(path, ["unbalance.0.mass=6e-3"])
    assert base.unbalance[0].mass == raw["unbalance"][0]["mass"] == 6e-3
