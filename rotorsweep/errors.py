"""Exceptions that rotorsweep raises for problems the user can act on."""


class RotorsweepError(Exception):
    """Base class of every error rotorsweep reports to the user as a message, not a traceback."""


class CaseError(RotorsweepError):
    """The case file, a ``--set`` override or a case dictionary is invalid; the message names the key."""


class SolverError(RotorsweepError):
    """The numerical solution failed (no convergence, step size collapse, non-finite state)."""


class OutputError(RotorsweepError):
    """An output path cannot be used: a directory, an input file, unwritable, too long, or being written."""


class OutputWriteError(RotorsweepError):
    """Writing an output failed (disk full, quota, file-size limit); the partial file has been removed."""
