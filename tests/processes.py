"""Synchronisation with a child process by what it shows, never by sleeping: a condition polled until a deadline."""

from __future__ import annotations

import contextlib
import math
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


def integrating(part: Path, reference: Path) -> Callable[[], bool]:
    """A condition that holds once the run writing ``part`` (its ``.part`` file) has a whole integrated chunk.

    ``reference``: a complete file of the same case ended after its first sample.  The run file stores
    each series in HDF5 chunks of one integration chunk's samples, written through (no chunk cache):
    the initial sample allocates the first chunk of every series, the first integrated chunk spills
    into the second, and only the second integrated chunk into the third.  ``reference`` holds the
    header, one chunk of every series and its closing metadata; ``part`` grows past it and one more
    chunk of every series only once the second integrated chunk is being appended, the first one whole.
    (Counting growths cannot tell: setting the file up grows it a dozen times, each seen or not.)
    """
    import h5py

    chunks: list[int] = []
    with h5py.File(reference, "r") as f:
        f.visititems(lambda _, item: chunks.append(item.dtype.itemsize * math.prod(item.chunks))
                     if isinstance(item, h5py.Dataset) and item.chunks else None)
    limit = reference.stat().st_size + sum(chunks)

    def condition() -> bool:
        with contextlib.suppress(OSError):
            return part.stat().st_size > limit
        return False

    return condition
