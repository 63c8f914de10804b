"""Synchronisation with a child process by what it shows, never by sleeping: a condition polled until a deadline."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from pathlib import Path


def wait_for(condition: Callable[[], bool], what: str, timeout: float = 180.0) -> None:
    """Poll ``condition`` until it holds; fail naming ``what`` after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.01)


def _signal_mask(pid: int, field: str, signum: int) -> bool:
    """Bit ``signum`` of the mask ``field`` in Linux /proc/``pid``/status (False once the process is gone)."""
    with contextlib.suppress(OSError):
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith(f"{field}:"):
                return bool(int(line.split()[1], 16) >> (signum - 1) & 1)
    return False


def catches(pid: int, signum: int) -> bool:
    """Whether process ``pid`` has a handler installed for ``signum``."""
    return _signal_mask(pid, "SigCgt", signum)


def delivered(pid: int, signum: int) -> bool:
    """Whether no ``signum`` is pending for process ``pid`` (a signal sent before has reached it)."""
    return not (_signal_mask(pid, "ShdPnd", signum) or _signal_mask(pid, "SigPnd", signum))


def integrating(part: Path) -> Callable[[], bool]:
    """A condition that holds once the run writing ``part`` (its ``.part`` file) has written an integrated chunk.

    The run file stores each series in HDF5 chunks of one integration chunk's samples, written through
    (no chunk cache): the file grows when the initial sample is written, and again when the first
    integrated chunk spills into the second HDF5 chunk.  So two growths past the first size seen mean
    that the integration is under way.
    """
    sizes: list[int] = []

    def condition() -> bool:
        with contextlib.suppress(OSError):
            size = part.stat().st_size
            if not sizes or size > sizes[-1]:
                sizes.append(size)
        return len(sizes) >= 3

    return condition
