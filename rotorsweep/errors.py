"""Exceptions that rotorsweep raises for problems the user can act on."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from .text import printable


class RotorsweepError(Exception):
    """Base class of every error rotorsweep reports to the user as a message, not a traceback.

    Messages quote keys, values and paths from the user's files: they are always :func:`printable`.
    """

    def __str__(self) -> str:
        return printable(super().__str__())

    def spelled(self, spelling: Callable[[str], str]) -> str:
        """The message, every parameter it names written as ``spelling(parameter)`` (the CLI: its option)."""
        return str(self)


class CaseError(RotorsweepError):
    """The case file, a ``--set`` override or a case dictionary is invalid; the message names the key."""


class InputError(CaseError):
    """A parameter of a call was given a value that is not allowed.

    ``parameter`` is the name of the Python parameter (``node``, ``jobs``, ``overrides``), ``value``
    the value as shown, ``allowed`` what is allowed instead: ``NAME VALUE: ALLOWED``.  Without a value
    (None) ``allowed`` is said of the parameter as a whole: ``NAME ALLOWED``.  ``allowed`` may name
    the ``related`` parameters as ``{name}``; :meth:`spelled` writes every name as a caller spells
    it (the CLI: as its option), ``str()`` as the parameter name.
    """

    def __init__(self, parameter: str, value: object, allowed: str, related: Sequence[str] = ()) -> None:
        self.parameter, self.value, self.allowed, self.related = parameter, value, allowed, tuple(related)
        super().__init__(self.spelled(str))

    def spelled(self, spelling: Callable[[str], str]) -> str:
        """The message with every parameter named by ``spelling(parameter)``."""
        allowed = self.allowed
        for name in self.related:
            allowed = allowed.replace(f"{{{name}}}", spelling(name))
        if self.value is None:
            return printable(f"{spelling(self.parameter)} {allowed}")
        return printable(f"{spelling(self.parameter)} {self.value}: {allowed}")


class SolverError(RotorsweepError):
    """The numerical solution failed (no convergence, step size collapse, non-finite state)."""


class _Forcible:
    """A refusal to start that the ``force`` parameter overrides; the message says so."""

    def __init__(self, problem: str) -> None:
        self.problem = problem
        super().__init__(self.spelled(str))

    def spelled(self, spelling: Callable[[str], str]) -> str:
        return printable(f"{self.problem}; pass {spelling('force')} to start anyway")


class TooLarge(_Forcible, CaseError):
    """The request does not fit in the RAM available or on the output's disk."""


class TooLong(_Forcible, SolverError):
    """The run-up would take too many integration steps."""


class OutputError(RotorsweepError):
    """An output path cannot be used: a directory, an input file, unwritable, too long, or being written."""


class OutputWriteError(RotorsweepError):
    """Writing an output failed (disk full, quota, file-size limit); the partial file has been removed."""
