"""Command-line interface. Thin: it loads cases, calls the core and reports errors as exit codes.

A new command is a function decorated with :func:`command`, taking ``CaseArg`` and ``SetOption``
parameters and calling :func:`load`; a :class:`CaseError` then exits with ``EXIT_INVALID``
and a :class:`SolverError` with ``EXIT_SOLVER``, each as one ``error: ...`` line on stderr.
"""

from rotorsweep import use_single_threaded_blas

use_single_threaded_blas()  # before numpy loads

import functools  # noqa: E402
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, NoReturn, TypeVar

import typer
from rich.console import Console

from rotorsweep import __version__
from rotorsweep.case import Case, case_to_toml, load_case
from rotorsweep.errors import CaseError, SolverError

EXIT_OK = 0
EXIT_INVALID = 2
EXIT_SOLVER = 3
EXIT_INTERRUPTED = 130

app = typer.Typer(
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

CaseArg = Annotated[Path, typer.Argument(help="Case file (TOML).", show_default=False)]
SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        metavar="KEY=VALUE",
        help="Override a case key, e.g. --set unbalance.0.mass=6e-3 (0-based array indices); repeatable.",
        show_default=False,
    ),
]

F = TypeVar("F", bound=Callable[..., object])


def fail(message: str, code: int) -> NoReturn:
    """Print ``error: message`` in red on stderr and exit with ``code``."""
    Console(stderr=True).print(f"error: {message}", style="red", markup=False, highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def load(path: Path, overrides: list[str] | None) -> Case:
    """Load and validate the case file ``path`` with its ``--set`` overrides."""
    return load_case(path, overrides or ())


def command(name: str | None = None, **options: object) -> Callable[[F], F]:
    """Register a function as a subcommand whose rotorsweep errors become messages and exit codes."""

    def register(func: F) -> F:
        @functools.wraps(func)
        def guarded(*args: object, **kwargs: object) -> object:
            try:
                return func(*args, **kwargs)
            except CaseError as exc:
                fail(str(exc), EXIT_INVALID)
            except SolverError as exc:
                fail(str(exc), EXIT_SOLVER)
            except KeyboardInterrupt:
                fail("interrupted", EXIT_INTERRUPTED)

        app.command(name, **options)(guarded)
        return func

    return register


def _print_version(value: bool) -> None:
    if value:
        typer.echo(f"rotorsweep {__version__}")
        raise typer.Exit(EXIT_OK)


@app.callback()
def main(
    version: Annotated[
        bool, typer.Option("--version", callback=_print_version, is_eager=True, help="Print the version and exit.")
    ] = False,
) -> None:
    """Nonlinear run-up of unbalanced flexible rotors through their critical speeds."""


@command()
def check(case: CaseArg, overrides: SetOption = None) -> None:
    """Validate a case and print it as TOML with every default filled in."""
    typer.echo(case_to_toml(load(case, overrides)), nl=False)


@command()
def modes(
    case: CaseArg,
    output: Annotated[Path, typer.Option("-o", "--output", help="HDF5 file to write.")] = Path("modes.h5"),
    as_json: Annotated[
        bool, typer.Option("--json", help="Print only a JSON summary (rad/s) on stdout instead of the table.")
    ] = False,
    overrides: SetOption = None,
) -> None:
    """Natural frequencies, Campbell diagram and critical speeds (up to modes.max_speed) of the linear rotor."""
    import json

    from rotorsweep.modal import modal_analysis, summary
    from rotorsweep.model import build_model
    from rotorsweep.modes_io import modes_table, write_modes

    loaded = load(case, overrides)
    settings = loaded.modes
    try:
        result = modal_analysis(build_model(loaded), settings.max_speed, settings.speeds, settings.count)
    except ValueError as exc:
        raise CaseError(f"modes: {exc}") from None
    write_modes(output, loaded, result)
    if as_json:
        typer.echo(json.dumps(summary(result)))
    else:
        Console().print(modes_table(result))


@command()
def run(
    case: CaseArg,
    output: Annotated[Path, typer.Option("-o", "--output", help="HDF5 result file to write.")] = Path("run.h5"),
    as_json: Annotated[bool, typer.Option("--json", help="Print only the JSON verdict on stdout.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar and no table.")] = False,
    overrides: SetOption = None,
) -> None:
    """Run the nonlinear run-up and write time histories, critical speeds and verdicts to HDF5."""
    import json
    import signal

    from rotorsweep.report import outcome_line, run_progress, verdict_table
    from rotorsweep.runup import run_case

    loaded = load(case, overrides)
    signal.signal(signal.SIGTERM, signal.default_int_handler)  # a killed batch job still leaves its file
    with run_progress(loaded.run.duration, enabled=not (quiet or as_json)) as progress:
        summary = run_case(loaded, output, progress)
    if as_json:
        typer.echo(json.dumps(summary.as_json()))
    elif not quiet:
        console = Console()
        if summary.verdict is not None:
            console.print(verdict_table(summary.verdict, title=loaded.title))
        console.print(outcome_line(summary.outcome, summary.verdict.final_speed if summary.verdict else None))
        console.print(f"wrote {output} ({summary.wall_time:.1f} s)")
    if summary.outcome == "failed":
        fail(summary.message, EXIT_SOLVER)


@command()
def show(result: Annotated[Path, typer.Argument(help="Result file written by `rotorsweep run`.")]) -> None:
    """Print the verdict table and key figures of an existing run result file."""
    from rotorsweep.report import show_run
    from rotorsweep.results import read_run

    if not result.is_file():
        raise CaseError(f"{result}: no such file")
    try:
        run_file = read_run(result)
    except (OSError, KeyError) as exc:
        raise CaseError(f"{result}: not a rotorsweep run file ({exc})") from None
    show_run(run_file, Console())


@command()
def waterfall(
    result: Annotated[Path, typer.Argument(help="Result file written by `rotorsweep run`.", show_default=False)],
    node: Annotated[int, typer.Option("--node", help="Node number, 1-based as in the paper.")] = 1,
    dof: Annotated[
        str, typer.Option("--dof", help="whirl (u + i v: forward > 0, backward < 0), u, v, phi or theta.")
    ] = "whirl",
    bands: Annotated[int, typer.Option("--bands", help="Number of spin-speed bands (one spectrum each).")] = 40,
    output: Annotated[Path, typer.Option("-o", "--output", help="HDF5 file to write.")] = Path("waterfall.h5"),
) -> None:
    """Spectrum of a node's response against spin speed (waterfall) from a run result file."""
    from rotorsweep.waterfall import waterfall_file

    waterfall_file(result, output, node=node, dof=dof, bands=bands)
    typer.echo(f"wrote {output}")


@command()
def plot(
    files: Annotated[list[Path], typer.Argument(help="Result files (several overlay for time, spin, orbit).")],
    kind: Annotated[str, typer.Option("--kind", help="time, spin, orbit, campbell, modes, waterfall or boundary.")],
    node: Annotated[int | None, typer.Option("--node", help="Node number, 1-based (default 1).")] = None,
    dof: Annotated[str | None, typer.Option("--dof", help="u, v, phi or theta (waterfall: also whirl).")] = None,
    rpm: Annotated[bool, typer.Option("--rpm", help="Speeds in rpm instead of rad/s.")] = False,
    envelope: Annotated[bool, typer.Option("--envelope", help="time: plot only the local maxima.")] = False,
    window: Annotated[str | None, typer.Option("--window", metavar="T0:T1", help="Time window (s).")] = None,
    output: Annotated[Path, typer.Option("-o", "--output", help="Figure to write (.png, .pdf, .svg).")] = Path(
        "plot.png"
    ),
) -> None:
    """Plot the paper's figures from result files (examples in docs/gallery.md); needs the plot extra."""
    from rotorsweep.plots import parse_window, save
    from rotorsweep.plots import plot as draw

    span = parse_window(window) if window is not None else None
    figure = draw(files, kind, node=node, dof=dof, rpm=rpm, envelope=envelope, window=span)
    save(figure, output)
    typer.echo(f"wrote {output}")


JobsOption = Annotated[
    int | None,
    typer.Option("--jobs", "-j", help="Local worker processes (default: all cores).", show_default=False),
]
SchedulerOption = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        metavar="ADDRESS",
        help="Run on an existing Dask distributed cluster instead, e.g. tcp://host:8786.",
        show_default=False,
    ),
]


@command()
def sweep(
    case: CaseArg,
    vary: Annotated[
        list[str],
        typer.Option(
            "--vary",
            metavar="KEY=V1,V2,...",
            help="A case key (as for --set) and its TOML values; repeatable: a grid over all, unless --zip.",
        ),
    ],
    output: Annotated[Path, typer.Option("-o", "--output", help="Directory for the point files and the summary.")],
    zipped: Annotated[
        bool, typer.Option("--zip", help="Take the --vary values in step (equal counts), not a grid.")
    ] = False,
    jobs: JobsOption = None,
    scheduler: SchedulerOption = None,
    overrides: SetOption = None,
) -> None:
    """Parameter study: one run file per point and summary.csv/.h5 in DIR; a rerun skips finished points."""
    from rotorsweep.executors import interruptible, open_runner, progress_bar
    from rotorsweep.sweep import build_study, describe, run_sweep

    study = build_study(case, vary, zipped, overrides or ())
    interruptible()  # SIGTERM too stops the study; finished points are kept, running ones redone
    with open_runner(jobs, scheduler) as runner, progress_bar("sweep", len(study.points)) as progress:
        result = run_sweep(study, output, runner, progress)
    typer.echo(describe(result))
    failed = result.count("failed")
    if failed:
        summary = output / "summary.csv"
        fail(f"{failed} of {len(result.rows)} points failed: see the message column of {summary}", EXIT_SOLVER)


@command()
def boundary(
    case: CaseArg,
    critical: Annotated[
        int, typer.Option("--critical", help="Forward critical speed to pass, numbered from 1 (lowest).")
    ],
    vary: Annotated[
        str, typer.Option("--vary", metavar="KEY=V1,V2,...", help="The key each value of which gets a threshold.")
    ],
    search: Annotated[str, typer.Option("--search", metavar="KEY=LO:HI", help="The key to bisect, and its bracket.")],
    tol: Annotated[
        float | None,
        typer.Option(
            "--tol", help="Bisection tolerance in the search key's unit (default: (HI - LO)/100).", show_default=False
        ),
    ] = None,
    output: Annotated[
        Path, typer.Option("-o", "--output", help="Directory for the run files and boundary.csv/.h5.")
    ] = Path("boundary"),
    jobs: JobsOption = None,
    scheduler: SchedulerOption = None,
    overrides: SetOption = None,
) -> None:
    """Stability boundary: per varied value, the smallest search value whose run passes critical speed K."""
    from rotorsweep.boundary import build_boundary, describe, run_boundary
    from rotorsweep.executors import interruptible, open_runner, progress_bar

    study = build_boundary(case, critical, vary, search, tol, overrides or ())
    interruptible()
    with open_runner(jobs, scheduler) as runner, progress_bar("boundary", study.expected_runs) as progress:
        result = run_boundary(study, output, runner, progress)
    for line in describe(result):
        typer.echo(line)
    failed = sum(bool(s.error) for s in result.searches)
    if failed:
        table = output / "boundary.csv"
        fail(f"{failed} of {len(result.searches)} searches stopped on a failed run: see {table}", EXIT_SOLVER)


@command()
def response(
    case: CaseArg,
    output: Annotated[Path, typer.Option("-o", "--output", help="HDF5 file to write.")] = Path("response.h5"),
    as_json: Annotated[bool, typer.Option("--json", help="Print only the JSON summary (SI) on stdout.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No table.")] = False,
    overrides: SetOption = None,
) -> None:
    """Steady 1X unbalance response, API 684 figures, resistive torque and run-up prediction per critical speed."""
    import json

    from rotorsweep.response_io import compute_response, response_table, summary, write_response

    loaded = load(case, overrides)
    result = compute_response(loaded)
    write_response(output, loaded, result)
    if as_json:
        typer.echo(json.dumps(summary(result)))
    elif not quiet:
        Console().print(response_table(result))
        typer.echo(f"wrote {output}")
