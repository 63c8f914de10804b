"""The one type of progress callback: how far a piece of work has come, out of how much.

``progress(done, total, **status)``: a run-up reports its simulated time (s) out of its duration,
with the spin ``speed`` (rad/s) and the criticals ``passed``; a study its runs done out of the runs
expected (which may change as it goes).  The terminal's bars are in ``report``.
"""

from __future__ import annotations

from typing import Protocol


class ProgressCallback(Protocol):
    """Called as work goes on, with the work ``done`` out of ``total`` and any figures of its state."""

    def __call__(self, done: float, total: float, /, **status: float) -> None: ...
