"""The public API: ``rotorsweep.NAME`` for each name of ``rotorsweep.PUBLIC``, whatever the layout."""

import subprocess
import sys

import rotorsweep


def test_every_public_name_is_the_object_its_module_defines():
    from importlib import import_module

    for name, module in rotorsweep.PUBLIC.items():
        assert getattr(rotorsweep, name) is getattr(import_module(f"rotorsweep.{module}"), name), name
    assert set(rotorsweep.PUBLIC) <= set(rotorsweep.__all__)


def test_importing_rotorsweep_loads_no_numpy():
    code = "import sys, rotorsweep; print(sorted({'numpy', 'scipy', 'numba', 'h5py'} & set(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
