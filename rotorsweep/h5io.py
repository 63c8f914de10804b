"""HDF5 helpers shared by every result file: atomic writes and datasets that carry their units."""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator, Sequence
from pathlib import Path

import h5py
import numpy as np

from . import __version__, interrupts
from .errors import OutputError, OutputWriteError

LOCK_SUFFIX = ".lock"
PART_SUFFIX = ".part"
_unclosable: list[h5py.File] = []  # files whose write failed: HDF5 crashes closing (or freeing) them


def unclosable_files() -> bool:
    """Whether a write failed in this process: it must then end with ``os._exit`` (HDF5 cannot close the file)."""
    return bool(_unclosable)


def _lock_holder(fd: int) -> str:
    """``pid N`` from a lock file, as its holder wrote it."""
    text = os.pread(fd, 32, 0).decode(errors="replace").strip()
    return f"pid {text}" if text.isdigit() else "another process"


@contextlib.contextmanager
def exclusive(lock: Path, subject: str | Path) -> Iterator[None]:
    """Hold an exclusive ``flock`` on the file ``lock`` (holding this pid); OutputError if another holds it.

    The lock file is removed on release.  A waiter may then hold a removed file's lock, so a
    lock counts only while ``lock`` still names the locked file.
    """
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _lock_holder(fd)
            os.close(fd)
            raise OutputError(f"{subject} is being written by {holder}; wait for it or write elsewhere") from None
        with contextlib.suppress(FileNotFoundError):
            if os.stat(lock).st_ino == os.fstat(fd).st_ino:
                break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield
    finally:
        lock.unlink(missing_ok=True)
        os.close(fd)


def file_lock(path: Path) -> Path:
    """The lock file guarding writes of ``path``."""
    return path.with_name(path.name + LOCK_SUFFIX)


def _check_names(path: Path, option: str) -> None:
    """Raise OutputError if a name in ``path``, with the ``.part`` suffix of writing, is too long."""
    limit = os.pathconf(path.anchor or ".", "PC_NAME_MAX") - len(PART_SUFFIX)
    for name in path.parts:
        if len(os.fsencode(name)) > limit:
            raise OutputError(f"{option} {path}: the name {name[:40]}... is too long: at most {limit} bytes")


def _make_directory(directory: Path, path: Path, option: str) -> None:
    """Create ``directory`` and its parents if missing; OutputError unless it is then a writable directory."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise OutputError(f"{option} {path}: {directory} or one of its parents is a file, not a directory") from None
    except OSError as exc:
        raise OutputError(f"{option} {path}: cannot create the directory {directory} ({exc.strerror})") from None
    if not os.access(directory, os.W_OK | os.X_OK):
        raise OutputError(f"{option} {path}: the directory {directory} is not writable")


def _check_not_input(path: Path, inputs: Sequence[str | Path], option: str) -> None:
    for given in inputs:
        if path.exists() and Path(given).exists() and os.path.samefile(path, given):
            raise OutputError(f"{option} {path}: that is the input {given}; write the output elsewhere")


def check_output_file(path: str | Path, inputs: Sequence[str | Path] = (), option: str = "-o") -> None:
    """Raise OutputError, before any work, unless ``path`` can be written as a new or replaced file.

    Refused: a name too long for the filesystem, a directory, one of the ``inputs``, a
    directory that cannot be created or written, and a file another process is writing.
    Missing parent directories are created.
    """
    path = Path(path)
    _check_names(path, option)
    if path.is_dir():
        raise OutputError(f"{option} {path}: is a directory; give a file name, e.g. {path / 'out.h5'}")
    _check_not_input(path, inputs, option)
    _make_directory(path.parent, path, option)
    with exclusive(file_lock(path), path):
        pass


def check_output_dir(path: str | Path, inputs: Sequence[str | Path] = (), option: str = "-o") -> None:
    """Raise OutputError, before any work, unless ``path`` is, or is created as, a writable directory."""
    path = Path(path)
    _check_names(path, option)
    _check_not_input(path, inputs, option)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{option} {path}: is a file; give a directory for the study")
    _make_directory(path, path, option)


def _write_failed(f: h5py.File, part: Path, path: Path, exc: OSError) -> OutputWriteError:
    """Drop the partial file of a failed write and keep ``f`` from ever being closed."""
    _unclosable.append(f)
    part.unlink(missing_ok=True)
    reason = os.strerror(exc.errno) if exc.errno else str(exc).split(" (", 1)[0]
    return OutputWriteError(f"cannot write {path}: {reason}; no file written, any earlier {path.name} is unchanged")


@contextlib.contextmanager
def atomic_h5(path: str | Path) -> Iterator[h5py.File]:
    """Open ``path.part`` for writing and rename it to ``path`` once closed, under ``path.lock``.

    If the body raises, the partial file is removed, so a half-written result never appears
    under the final name.  Callers that must keep a file on failure (an interrupted run)
    catch the exception inside the body and record it there.  A failed write (disk full,
    quota) raises OutputWriteError.  An interrupt while the complete file is closed and
    renamed is raised after the rename, so it cannot lose the file.
    """
    path = Path(path)
    part = path.with_name(path.name + PART_SUFFIX)
    part.parent.mkdir(parents=True, exist_ok=True)
    with exclusive(file_lock(path), path):
        try:
            f = h5py.File(part, "w", libver="latest")
        except OSError as exc:
            part.unlink(missing_ok=True)
            raise OutputWriteError(f"cannot write {path}: {exc}") from None
        try:
            f.attrs["rotorsweep_version"] = __version__
            yield f
        except OSError as exc:
            raise _write_failed(f, part, path, exc) from None
        except BaseException:
            try:
                f.close()
            except OSError:
                _unclosable.append(f)
            part.unlink(missing_ok=True)
            raise
        with interrupts.deferred():
            try:
                f.close()
            except OSError as exc:
                raise _write_failed(f, part, path, exc) from None
            os.replace(part, path)


def dataset(group: h5py.Group, name: str, data, units: str, dims: tuple[str, ...] = (), **kwargs) -> h5py.Dataset:
    """Create a dataset with a ``units`` attribute (SI) and, optionally, named dimensions.

    ``dims`` names each axis; an axis whose name is a dataset in the same group becomes a
    dimension scale, so netCDF readers (``xarray`` with ``engine="h5netcdf"``) see named
    coordinates.
    """
    ds = group.create_dataset(name, data=data, **kwargs)
    ds.attrs["units"] = units
    for axis, dim in enumerate(dims):
        if dim == name:
            ds.make_scale(dim)
        elif dim in group:
            ds.dims[axis].attach_scale(group[dim])
    return ds


def string_attr(obj: h5py.HLObject, name: str, value: str) -> None:
    """Store ``value`` as a variable-length UTF-8 string attribute."""
    obj.attrs.create(name, value, dtype=h5py.string_dtype("utf-8"))


def read_string_attr(obj: h5py.HLObject, name: str) -> str:
    value = obj.attrs[name]
    return value.decode() if isinstance(value, bytes) else str(value)


def as_array(ds: h5py.Dataset) -> np.ndarray:
    return np.asarray(ds[()])
