"""Run result files as an :class:`xarray.DataTree` (the ``xarray`` extra: xarray and h5netcdf).

``xarray.open_dataset(path, engine="h5netcdf", group="response")`` sees the dimensions of a
group but not the ``time`` and ``node`` coordinates, which live at the root; a DataTree inherits
them.  :func:`open_run` also names the dimensions that the file leaves anonymous: ``passage`` in
the ``verdict`` of a file written before it had that dimension scale, and ``forward`` and
``backward`` in ``critical_speeds``.  Variables are read lazily; close the tree when done.
"""

from __future__ import annotations

from pathlib import Path

from .readers import open_result

ANONYMOUS = "phony_dim_"
"""How h5netcdf names a dimension that has no dimension scale."""


def _xarray():
    try:
        import xarray
    except ImportError:
        raise ImportError("rotorsweep.open_run needs xarray and h5netcdf: pip install 'rotorsweep[xarray]'") from None
    return xarray


def _anonymous(dataset) -> list[str]:
    return [dim for dim in dataset.dims if str(dim).startswith(ANONYMOUS)]


def _with_passage(verdict):
    """The verdict group of a file written before it had a ``passage`` dimension scale, with it named
    and numbered 1..P."""
    if "passage" in verdict.dims or not _anonymous(verdict):
        return verdict
    (dim,) = _anonymous(verdict)
    attrs = {"units": "1", "long_name": "number of the judged passage (a critical speed met in one direction)"}
    named = verdict.rename_dims({dim: "passage"})
    return named.assign_coords(passage=("passage", list(range(1, named.sizes["passage"] + 1)), attrs))


def _named_criticals(speeds):
    """The critical_speeds group with each variable on a dimension of its own name, as in a modes file."""
    xr = _xarray()
    if not _anonymous(speeds):
        return speeds
    coords = {name: (name, variable.values, variable.attrs) for name, variable in speeds.data_vars.items()}
    return xr.Dataset(coords=coords, attrs=speeds.attrs)


def open_run(path: str | Path):
    """The run result file ``path`` as an :class:`xarray.DataTree` with coordinates on every group.

    Raises :class:`rotorsweep.files.readers.FileKindError` when ``path`` is not a run file.
    """
    xr = _xarray()
    with open_result(path, "run"):
        pass
    tree = xr.open_datatree(path, engine="h5netcdf", phony_dims="sort")
    for name, fix in (("verdict", _with_passage), ("critical_speeds", _named_criticals)):
        if name in tree.children:
            tree[name].dataset = fix(tree[name].to_dataset(inherit=False))
    return tree
