"""rotorsweep: nonlinear run-up of unbalanced flexible rotors through their critical speeds."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("rotorsweep")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"


def use_single_threaded_blas() -> None:
    """Default the BLAS/OpenMP thread counts to 1 (set before numpy loads; explicit settings win).

    Every matrix of rotorsweep is small (tens of rows): threaded BLAS only adds synchronisation,
    and with several runs at once it oversubscribes the cores (a 40-element run went from 6.5 s
    to 20 s on a loaded 2-core machine).  The CLI calls this at start; the local process pool
    calls it so its spawned workers inherit it.
    """
    import os

    for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(name, "1")


def __getattr__(name: str):
    """``open_run`` on first use, so that importing rotorsweep loads neither numpy nor xarray."""
    if name == "open_run":
        from .files.xarray_io import open_run

        return open_run
    raise AttributeError(f"module 'rotorsweep' has no attribute {name!r}")


__all__ = ["__version__", "open_run", "use_single_threaded_blas"]
