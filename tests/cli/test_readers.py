"""Every reader (show, waterfall, each plot kind) answers a bad file with one `error:` line and exit 2;
user text (titles) is shown as written; the verdict table fits in 80 columns; open_run."""

import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import h5py
import numpy as np
import pytest
from rich.console import Console

from rotorsweep.analysis.modal import modal_analysis
from rotorsweep.analysis.verdict import Verdict
from rotorsweep.files.h5io import atomic_h5, dataset, string_attr
from rotorsweep.files.modes_io import write_modes
from rotorsweep.files.readers import TITLE_LIMIT, FileKindError, open_result, shorten
from rotorsweep.files.results import read_run
from rotorsweep.rotor.case import case_to_toml, load_case
from rotorsweep.rotor.model import build_model
from rotorsweep.simulation.runup import run_case
from rotorsweep.simulation.waterfall import waterfall_file
from rotorsweep.ui import cli
from rotorsweep.ui.report import VERDICT_COLUMNS, Column, verdict_table

pytest.importorskip("matplotlib")
from rotors import PAPER_CASE as PAPER
from rotors import runner

SHORT = ["run.duration=0.2", "run.output_rate=500"]


PLOT_KINDS = ("time", "spin", "orbit", "waterfall", "campbell", "modes", "boundary", "torque", "bode", "polar")


READERS = [("show",), ("waterfall",)] + [("plot", kind) for kind in PLOT_KINDS]


SERIES = (
    "time", "spin/angle", "spin/speed", "response/u", "response/v", "response/phi", "response/theta",
    *(f"energy/{name}" for name in ("kinetic", "potential", "drive_work", "load_work", "dissipated")),
)


@pytest.fixture(scope="session")
def good(tmp_path_factory) -> dict[str, Path]:
    """A short run, a modes file and a waterfall file, as rotorsweep writes them."""
    root = tmp_path_factory.mktemp("readers")
    paths = {"run": root / "run.h5", "modes": root / "modes.h5", "waterfall": root / "wf.h5"}
    run_case(load_case(PAPER, SHORT), paths["run"])
    case = load_case(PAPER, ["modes.speeds=5"])
    write_modes(paths["modes"], case, modal_analysis(build_model(case), case.modes.max_speed, 5, case.modes.count))
    waterfall_file(paths["run"], paths["waterfall"], bands=4)
    return paths


def invoke(reader: tuple[str, ...], path: Path, tmp_path: Path):
    command, *kind = reader
    args = [command, str(path)]
    if command == "plot":
        args += ["--kind", kind[0]]
    if command != "show":
        args += ["-o", str(tmp_path / ("out.png" if command == "plot" else "out.h5"))]
    return runner.invoke(cli.app, args)


def assert_one_error_line(result, path: Path, *fragments: str) -> None:
    assert result.exit_code == cli.EXIT_INVALID, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and path.name in lines[0], result.stderr
    assert all(fragment in lines[0] for fragment in fragments), lines[0]


# --- bad files ---------------------------------------------------------------------------------


def _missing(path: Path, good: dict) -> None:
    pass


def _text(path: Path, good: dict) -> None:
    path.write_text("title = 'not HDF5'\n")


def _empty_file(path: Path, good: dict) -> None:
    path.write_bytes(b"")


def _truncated(fraction: float):
    def make(path: Path, good: dict) -> None:
        data = good["run"].read_bytes()
        path.write_bytes(data[: int(len(data) * fraction)])

    return make


def _foreign(path: Path, good: dict) -> None:
    with h5py.File(path, "w") as f:
        f["x"] = np.arange(3.0)
        f.attrs["case"] = "not TOML ["


def _empty_hdf5(path: Path, good: dict) -> None:
    h5py.File(path, "w").close()


def _empty_groups(path: Path, good: dict) -> None:
    with h5py.File(path, "w") as f:
        for group in ("response", "spin", "energy", "verdict", "campbell", "critical_speeds", "fit"):
            f.create_group(group)


def _unknown_kind(path: Path, good: dict) -> None:
    shutil.copy(good["run"], path)
    with h5py.File(path, "a") as f:
        f.attrs["kind"] = "spreadsheet"


def _run_without_a_series(path: Path, good: dict) -> None:
    shutil.copy(good["run"], path)
    with h5py.File(path, "a") as f:
        f.attrs["kind"] = "run"
        del f["response/theta"]


def _ragged_run(path: Path, good: dict) -> None:
    shutil.copy(good["run"], path)
    with h5py.File(path, "a") as f:
        f["spin/speed"].resize((3,))


def _damaged_verdict(path: Path, good: dict) -> None:
    shutil.copy(good["run"], path)
    with h5py.File(path, "a") as f:
        del f["verdict"]
        f.create_group("verdict")


def _string_series(path: Path, good: dict) -> None:
    shutil.copy(good["run"], path)
    with h5py.File(path, "a") as f:
        del f["nodes/z"]
        f["nodes/z"] = np.array(["a", "b"], dtype=object)


BAD_FILES = {
    "missing": _missing,
    "text": _text,
    "empty file": _empty_file,
    "truncated at 1 %": _truncated(0.01),
    "truncated at 50 %": _truncated(0.5),
    "truncated at 99 %": _truncated(0.99),
    "foreign HDF5": _foreign,
    "empty HDF5": _empty_hdf5,
    "empty groups": _empty_groups,
    "unknown kind": _unknown_kind,
    "run without a series": _run_without_a_series,
    "ragged run": _ragged_run,
    "string dataset": _string_series,
}


@pytest.mark.parametrize("reader", READERS, ids=" ".join)
@pytest.mark.parametrize("make", BAD_FILES.values(), ids=BAD_FILES.keys())
def test_every_reader_answers_a_bad_file_in_one_line(good, tmp_path, reader, make):
    path = tmp_path / "bad.h5"
    make(path, good)
    assert_one_error_line(invoke(reader, path, tmp_path), path)


@pytest.mark.parametrize("reader", [("show",), ("plot", "spin")], ids=" ".join)
def test_a_damaged_verdict_group_is_one_line(good, tmp_path, reader):
    path = tmp_path / "bad.h5"
    _damaged_verdict(path, good)
    assert_one_error_line(invoke(reader, path, tmp_path), path, "damaged run file")


def _edited(kind: str, edit):
    def make(path: Path, good: dict) -> None:
        shutil.copy(good[kind], path)
        with h5py.File(path, "a") as f:
            edit(f)

    return make


def _replace(name: str, data) -> Callable[[h5py.File], None]:
    def edit(f: h5py.File) -> None:
        del f[name]
        f[name] = data

    return edit


DAMAGED = {
    "waterfall dof": ("waterfall", _edited("waterfall", lambda f: f.attrs.modify("dof", "sideways")), "dof = 'sideways'"),
    "waterfall amplitude": ("waterfall", _edited("waterfall", _replace("amplitude", np.zeros((2, 2)))),
                            "'amplitude' has shape (2, 2)"),
    "campbell frequency": ("campbell", _edited("modes", _replace("campbell/frequency", np.zeros(3))),
                           "'campbell/frequency' has shape (3,)"),
    "modes shape": ("modes", _edited("modes", lambda f: f.__delitem__("critical_speeds/mode_shape_real")),
                    "damaged modes file"),
}


@pytest.mark.parametrize("kind, make, fragment", DAMAGED.values(), ids=DAMAGED.keys())
def test_damaged_modes_and_waterfall_files_are_one_line(good, tmp_path, kind, make, fragment):
    path = tmp_path / "bad.h5"
    make(path, good)
    assert_one_error_line(invoke(("plot", kind), path, tmp_path), path, fragment)


@pytest.mark.parametrize(
    "make, fragment",
    [
        (_missing, "no such file"),
        (_text, "not readable as HDF5"),
        (_foreign, "not a rotorsweep run file: it is an HDF5 file that rotorsweep did not write"),
        (_unknown_kind, "it is a 'spreadsheet' file"),
        (_run_without_a_series, "damaged run file: no numeric dataset 'response/theta'"),
        (_ragged_run, "damaged run file: 'spin/speed' has shape (3,), expected (101,) (time)"),
    ],
)
def test_the_message_says_what_is_wrong(good, tmp_path, make, fragment):
    path = tmp_path / "bad.h5"
    make(path, good)
    assert_one_error_line(invoke(("show",), path, tmp_path), path, fragment)


@pytest.mark.parametrize("reader", [r for r in READERS if r[-1] not in ("time", "spin", "orbit", "waterfall", "torque", "show")],
                         ids=" ".join)
def test_a_run_file_given_to_another_kind_names_both(good, tmp_path, reader):
    expected = {"campbell": "modes", "modes": "modes", "boundary": "boundary", "bode": "response",
                "polar": "response"}[reader[-1]]
    result = invoke(reader, good["run"], tmp_path)
    assert_one_error_line(result, good["run"], f"not a rotorsweep {expected} file: it is a 'run' file")


@pytest.fixture(scope="session")
def zero_samples(good, tmp_path_factory) -> Path:
    """The short run cut to 0 samples, as a run interrupted before its first sample leaves it."""
    path = tmp_path_factory.mktemp("zero") / "zero.h5"
    shutil.copy(good["run"], path)
    with h5py.File(path, "a") as f:
        for name in SERIES:
            f[name].resize((0, *f[name].shape[1:]))
        f.attrs["outcome"] = "interrupted"
    return path


@pytest.mark.parametrize("reader", [("waterfall",), *(("plot", k) for k in ("time", "spin", "orbit", "waterfall"))],
                         ids=" ".join)
def test_a_run_with_no_samples_is_one_line(zero_samples, tmp_path, reader):
    result = invoke(reader, zero_samples, tmp_path)
    assert_one_error_line(result, zero_samples, "no samples", "interrupted")


def test_show_reports_a_run_with_no_samples(zero_samples):
    result = runner.invoke(cli.app, ["show", str(zero_samples)])
    assert result.exit_code == 0 and "0 samples" in result.stdout and "interrupted" in result.stdout


def test_good_files_still_read(good, tmp_path):
    """Each reader accepts the files rotorsweep writes, and makes what it is for from them."""
    with h5py.File(good["run"]) as f:
        outcome = f.attrs["outcome"]
    shown = invoke(("show",), good["run"], tmp_path)
    assert shown.exit_code == 0 and outcome in shown.stdout and good["run"].name in shown.stdout, shown.output
    made = invoke(("waterfall",), good["run"], tmp_path)
    assert made.exit_code == 0, made.output
    with h5py.File(tmp_path / "out.h5") as f:
        assert f.attrs["kind"] == "waterfall" and f["amplitude"].size > 0
    for reader, path in [(("plot", "campbell"), good["modes"]), (("plot", "waterfall"), good["waterfall"]),
                         (("plot", "spin"), good["run"])]:
        (tmp_path / "out.png").unlink(missing_ok=True)
        result = invoke(reader, path, tmp_path)
        assert result.exit_code == 0, result.output
        assert (tmp_path / "out.png").read_bytes().startswith(b"\x89PNG"), reader


def test_run_files_are_read_with_or_without_a_kind_attribute(good, tmp_path):
    path = tmp_path / "kind.h5"
    shutil.copy(good["run"], path)
    with h5py.File(path, "a") as f:
        string_attr(f, "kind", "run")
    assert read_run(path).samples == read_run(good["run"]).samples == 101


def test_read_errors_inside_a_reader_become_file_kind_errors(good):
    with pytest.raises(FileKindError, match="damaged run file"), open_result(good["run"], "run") as f:
        f["no/such/dataset"]
    assert issubclass(FileKindError, ValueError)  # sweeps treat an unreadable point file as not done


def boundary_file(path: Path, threshold: np.ndarray) -> None:
    """A boundary.h5 as `rotorsweep boundary` writes it; NaN thresholds and fits when every bracket was invalid."""
    vary = np.array([1e-3, 3e-3])
    with atomic_h5(path) as f:
        string_attr(f, "kind", "boundary")
        string_attr(f, "case", case_to_toml(load_case(PAPER)))
        f.attrs["critical"] = np.int64(2)
        string_attr(f, "vary_key", "unbalance.0.mass")
        string_attr(f, "search_key", "drive.torque")
        dataset(f, "vary", vary, "kg", ("vary",))
        dataset(f, "threshold", threshold, "N m", ("vary",))
        dataset(f, "bracket_low", threshold - 0.01, "N m", ("vary",))
        dataset(f, "bracket_high", threshold, "N m", ("vary",))
        fit = f.create_group("fit")
        dataset(fit, "linear", np.full(2, np.nan), "N m/kg, N m")
        dataset(fit, "cubic", np.full(4, np.nan), "N m/kg^3, N m/kg^2, N m/kg, N m")


def test_boundary_plot_of_a_study_without_any_threshold_is_one_line(tmp_path):
    path = tmp_path / "boundary.h5"
    boundary_file(path, np.full(2, np.nan))
    assert_one_error_line(invoke(("plot", "boundary"), path, tmp_path), path, "no search found a threshold")
    boundary_file(path, np.array([0.1, np.nan]))  # one threshold: drawn, without fits
    assert invoke(("plot", "boundary"), path, tmp_path).exit_code == 0


# --- user text ---------------------------------------------------------------------------------


MARKUP = r"Rig [/] 3 [red]g[/red] $\undefined$ [bold]"


def one_line(text: str) -> str:
    """``text`` with its line breaks (rich wraps at 80 columns) and runs of spaces as one space."""
    return " ".join(text.split())


@pytest.fixture(scope="session")
def titled(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("titled") / "titled.h5"
    overrides = [*SHORT, f"title='{MARKUP}'"]
    result = runner.invoke(cli.app, ["run", str(PAPER), *(f"--set={s}" for s in overrides), "-o", str(path)])
    assert result.exit_code == 0, result.output
    assert MARKUP in one_line(result.stdout)  # the verdict table's title, as written
    return path


def test_show_prints_markup_in_a_title_as_written(titled):
    result = runner.invoke(cli.app, ["show", str(titled)])
    assert result.exit_code == 0, result.output
    assert MARKUP in one_line(result.stdout)


@pytest.mark.parametrize("kind", ["time", "spin", "orbit", "waterfall"])
def test_plots_draw_a_dollar_title_as_written(titled, tmp_path, kind):
    from rotorsweep.ui.figures import plot_files

    fig = plot_files(titled, kind)
    fig.savefig(tmp_path / "title.png")  # mathtext would raise on \undefined
    assert fig.get_suptitle().replace(r"\$", "$") == MARKUP
    assert invoke(("plot", kind), titled, tmp_path).exit_code == 0


def test_a_long_unbroken_title_is_shortened(good, tmp_path):
    path = tmp_path / "long.h5"
    shutil.copy(good["run"], path)
    with h5py.File(path, "a") as f:
        string_attr(f, "case", case_to_toml(load_case(PAPER, ["title='" + "x" * 100_000 + "'"])))
    result = runner.invoke(cli.app, ["show", str(path)])
    assert result.exit_code == 0
    assert len(result.stdout) < 2000 and "x" * (TITLE_LIMIT - 1) + "…" in result.stdout.replace("\n", "")
    assert shorten("a\nb   c") == "a b c"


# --- the verdict table in 80 columns -----------------------------------------------------------


def verdict(count: int = 3, whirl: list[int] | None = None) -> Verdict:
    """A verdict with wide values: 4-digit speeds, a capture and a criticial not passed."""
    rows = np.arange(count)
    return Verdict(
        outcome="captured", index=rows + 1, direction=np.where(rows == 3, -1, 1),
        criticals=np.array([166.2, 304.1, 1054.31, 2733.4])[rows],
        whirl=np.array(whirl or [1] * count), crossing=np.array([166.2, 304.1, 1054.31, 2733.4])[rows],
        passed=rows == 0, passage_time=np.where(rows == 0, 12.345, np.nan), peak_amplitude=np.full(count, 2.9e-3),
        peak_node=np.full(count, 12), peak_time=np.full(count, 29.9), peak_speed=np.full(count, 1054.3),
        peak_bearing_load=np.full(count, 1234.5), peak_bearing=np.full(count, 2),
        captured_index=2, captured_speed=303.9, final_speed=303.9, spin_acceleration=0.0, nominal_acceleration=1.0,
    )


def rendered(table) -> str:
    console = Console(width=80, record=True)
    console.print(table)
    return console.export_text()


@pytest.mark.parametrize("all_columns", [False, True])
def test_verdict_table_fits_80_columns_with_units_below_the_names(all_columns):
    text = rendered(verdict_table(verdict(4), title="Table 2", all_columns=all_columns))
    assert "…" not in text and max(map(len, text.splitlines())) <= 80
    for unit in ("(rad/s)", "(s)", "(mm)") + (("(rpm)",) if all_columns else ()):
        assert unit in text
    assert ("(rpm)" in text) == all_columns
    assert all(word in text for word in ("passed", "captured", "not", "1054.31", "1234.5", "(N)", "4↓"))
    assert ("not passed" in text) != all_columns  # with every column, the two words wrap onto two lines


@pytest.mark.parametrize("all_columns", [False, True])
def test_the_whirl_of_backward_and_planar_criticals_fits_80_columns(all_columns):
    """Anisotropic supports: a whirl column tells which critical is forward, backward or planar."""
    text = rendered(verdict_table(verdict(4, whirl=[1, -1, 0, 1]), title="Table 2", all_columns=all_columns))
    assert "…" not in text and max(map(len, text.splitlines())) <= 80
    assert all(word in text for word in ("whirl", "fwd", "bwd", "plan", "1054.31", "(N)"))
    assert "whirl" not in rendered(verdict_table(verdict(4), all_columns=all_columns))  # all forward: no news


def test_one_more_column_still_fits_80_columns(monkeypatch):
    extra = Column("margin", "%", lambda v, k: "12345.6")
    monkeypatch.setattr("rotorsweep.ui.report.VERDICT_COLUMNS", (*VERDICT_COLUMNS, extra))
    text = rendered(verdict_table(verdict(4)))
    assert "…" not in text and "12345.6" in text and "(%)" in text


@pytest.fixture(scope="session")
def judged(tmp_path_factory) -> Path:
    """A short run that starts just below the first critical speed (166.2 rad/s), so it is judged."""
    path = tmp_path_factory.mktemp("judged") / "judged.h5"
    run_case(load_case(PAPER, [*SHORT, "drive.initial_speed=160"]), path)
    return path


def test_open_run_puts_coordinates_on_every_group(judged):
    from rotorsweep import open_run

    with open_run(judged) as tree, h5py.File(judged) as f:
        for node in tree.subtree:
            dataset = node.to_dataset()
            assert set(dataset.dims) <= set(dataset.coords), (node.path, dataset.dims)
        assert tree["response/u"].dims == ("time", "node")
        np.testing.assert_array_equal(tree["response"]["time"], f["time"][()])
        np.testing.assert_array_equal(tree["nodes"]["node"], f["node"][()])
        assert tree["verdict/peak_amplitude"].dims == ("passage",) and tree["verdict"]["passage"].values.tolist() == [1]
        assert tree["verdict/peak_amplitude"].attrs["units"] == "m"
        np.testing.assert_array_equal(tree["critical_speeds"]["forward"], f["critical_speeds/forward"][()])


def test_open_run_names_the_passage_dimension_of_an_older_file(judged, tmp_path):
    """A verdict group without the ``passage`` dimension scale (files before it) gets one, numbered 1..P."""
    from rotorsweep import open_run

    path = tmp_path / "older.h5"
    shutil.copy(judged, path)
    with h5py.File(path, "a") as f:
        old = {name: (f["verdict"][name][()], dict(f["verdict"][name].attrs)) for name in f["verdict"]}
        attrs = dict(f["verdict"].attrs)
        del f["verdict"]
        g = f.create_group("verdict")
        g.attrs.update(attrs)
        for name, (data, ds_attrs) in old.items():
            if name != "passage":
                g.create_dataset(name, data=data).attrs.update({k: v for k, v in ds_attrs.items() if k == "units"})
    with open_run(path) as tree:
        assert tree["verdict/peak_amplitude"].dims == ("passage",)
        assert tree["verdict"]["passage"].values.tolist() == [1]


def test_open_run_refuses_other_files(good):
    from rotorsweep import open_run

    with pytest.raises(FileKindError, match="not a rotorsweep run file: it is a 'modes' file"):
        open_run(good["modes"])


def test_importing_rotorsweep_loads_neither_numpy_nor_xarray_and_open_run_loads_xarray_when_called():
    code = ("import sys, rotorsweep; print(sorted({'numpy', 'xarray'} & set(sys.modules))); "
            "open_run = rotorsweep.open_run; print(callable(open_run), 'xarray' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split("\n")[:2] == ["[]", "True False"]


def test_a_run_file_from_before_directions_and_bearing_loads_still_shows(judged, tmp_path):
    """A verdict without ``direction``, ``peak_bearing_load``, ``peak_bearing`` and ``stop_time`` (files of
    rotorsweep 0.1): every passage going up, no bearing load, not stopped."""
    from rotorsweep.files.results import read_run

    path = tmp_path / "older.h5"
    shutil.copy(judged, path)
    with h5py.File(path, "a") as f:
        for name in ("direction", "peak_bearing_load", "peak_bearing"):
            del f["verdict"][name]
        del f["verdict"].attrs["stop_time"]
    verdict = read_run(path).verdict
    assert verdict.direction.tolist() == [1] and np.isnan(verdict.peak_bearing_load).all()
    assert np.isnan(verdict.stop_time)
    result = runner.invoke(cli.app, ["show", str(path)])
    assert result.exit_code == 0 and "passed" in result.stdout
