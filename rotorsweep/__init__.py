"""rotorsweep: nonlinear run-up of unbalanced flexible rotors through their critical speeds."""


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


PUBLIC = {
    "load_case": "rotor.case",
    "case_from_dict": "rotor.case",
    "build_model": "rotor.model",
    "plan_run": "simulation.plan",
    "run_case": "simulation.runup",
    "read_run": "files.results",
    "open_run": "files.xarray_io",
    "modal_analysis": "analysis.modal",
    "compute_response": "simulation.response_io",
}
"""The public API: each name from the module that defines it, loaded on first use (the layout may move)."""


def __getattr__(name: str):
    """A name of :data:`PUBLIC` on first use, so that importing rotorsweep loads neither numpy nor xarray.

    ``__version__`` too is looked up on first use: the CLI's entry point imports this package before
    it installs its signal handlers, so nothing slow may run here.
    """
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            return version("rotorsweep")
        except PackageNotFoundError:  # running from a source tree that is not installed
            return "0.0.0+unknown"
    if name in PUBLIC:
        from importlib import import_module

        return getattr(import_module(f".{PUBLIC[name]}", __name__), name)
    raise AttributeError(f"module 'rotorsweep' has no attribute {name!r}")


__all__ = ["__version__", "use_single_threaded_blas", *PUBLIC]
