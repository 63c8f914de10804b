"""Result files (HDF5): atomic writes, the file-kind check, run and modes files, the xarray view."""
