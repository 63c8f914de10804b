"""Plot helpers: peaks, case labels, mode centrelines and window parsing."""

import numpy as np
import pytest

from rotorsweep.errors import CaseError

# --- pure helpers (no matplotlib needed) ------------------------------------------------------


def test_local_maxima_are_the_peaks_of_the_signal():
    from rotorsweep.ui.plots import local_maxima

    t = np.linspace(0.0, 1.0, 1001)
    y = (1 + t) * np.sin(2 * np.pi * 5 * t)
    peaks = local_maxima(y)
    np.testing.assert_allclose(t[peaks], 0.05 + 0.2 * np.arange(5), atol=2e-3)
    assert local_maxima(np.array([0.0, 1.0, 1.0, 0.0, 2.0, 0.0])).tolist() == [1, 4]


def test_case_labels_name_only_the_keys_that_differ():
    from rotorsweep.ui.plots import case_labels, flatten

    assert flatten({"a": {"b": 1}, "u": [{"m": 2.0}, {"m": 3.0}]}) == {"a.b": 1, "u.0.m": 2.0, "u.1.m": 3.0}
    cases = ['t = "x"\n[d]\ntorque = 0.1\nkind = "torque"\n', 't = "x"\n[d]\ntorque = 0.2\nkind = "torque"\n']
    assert case_labels(cases, ["a.h5", "b.h5"]) == ["d.torque = 0.1", "d.torque = 0.2"]
    assert case_labels([cases[0], cases[0]], ["a.h5", "b.h5"]) == ["a.h5", "b.h5"]


def test_centreline_of_a_circular_forward_mode_is_its_real_shape():
    from rotorsweep.ui.plots import centreline

    deflection = np.array([0.5, 1.0, -0.3])
    shape = np.zeros(12, dtype=complex)
    shape[0::4], shape[1::4] = -1j * deflection, deflection  # peak on v: the orbit is seen along y
    np.testing.assert_allclose(centreline(shape), deflection, atol=1e-15)


def test_parse_window_errors_name_the_parameter():
    from rotorsweep.ui.plots import parse_window

    assert [parse_window(text) for text in ("1.5:2", ":2", "3:")] == [(1.5, 2.0), (None, 2.0), (3.0, None)]
    for bad in ("2", "a:b", "2:1"):
        with pytest.raises(CaseError, match="^window "):
            parse_window(bad)
