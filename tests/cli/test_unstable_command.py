"""The self-excited whirl through the commands: modes' onset speed, a run's outcome ``unstable``, show, studies."""

from __future__ import annotations

import json

import h5py
import pytest
from typer.testing import CliRunner

from rotors import ROOT
from rotorsweep.files.modes_io import read_modes
from rotorsweep.files.results import read_run
from rotorsweep.studies.study import PassageFigures, Row
from rotorsweep.ui import cli

CASE = ROOT / "cases" / "internal_damping.toml"
runner = CliRunner()


def test_modes_reports_the_onset_of_instability(tmp_path):
    out = tmp_path / "m.h5"
    result = runner.invoke(cli.app, ["modes", str(CASE), "-o", str(out), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    onset = summary["instability_onset_speed"]
    first = summary["critical_speeds"]["forward"][0]
    assert 1.2 * first < onset < 2.0 * first  # past the first critical, as the case is meant
    assert summary["instability"]["whirl"] == "forward"
    assert summary["instability"]["frequency"] == pytest.approx(first, rel=0.05)
    stored = read_modes(out).instability
    assert stored.speed == onset and stored.whirl == 1
    with h5py.File(out) as f:
        assert "rad/s" in f["instability"].attrs["units"]
    table = runner.invoke(cli.app, ["modes", str(CASE), "-o", str(tmp_path / "t.h5")])
    assert "instability onset: " in table.output


@pytest.mark.slow
def test_run_stops_unstable_and_show_says_so(tmp_path):
    """The example case passes its first critical, stops ``unstable`` past the onset, and its file says so."""
    out = tmp_path / "r.h5"
    result = runner.invoke(cli.app, ["run", str(CASE), "-o", str(out), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["outcome"] == "unstable"
    assert summary["criticals"][0]["passed"]
    whirl = summary["instability"]
    onset = json.loads(runner.invoke(cli.app, ["modes", str(CASE), "-o", str(tmp_path / "m.h5"),
                                               "--json"]).stdout)["instability_onset_speed"]
    assert whirl["sense"] == "forward"
    assert whirl["onset_speed"] == pytest.approx(onset, rel=1e-2)
    run = read_run(out)
    assert run.outcome == "unstable" and run.verdict.instability.onset_speed == whirl["onset_speed"]
    assert run.duration < 8.0  # stopped before the case's duration
    shown = runner.invoke(cli.app, ["show", str(out)])
    assert "unstable: a forward whirl" in shown.output


def test_studies_count_unstable_as_completed_and_not_passed():
    row = Row("unstable", passages={(1, 1): PassageFigures(300.0, True, 1e-4, 10.0)})
    assert row.completed
    assert not row.passed_at(1)
    assert Row("passed", passages={(1, 1): PassageFigures(300.0, True, 1e-4, 10.0)}).passed_at(1)
