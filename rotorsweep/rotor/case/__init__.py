"""The case: schema (``schema``), key paths and values as text (``keys``), one-line error messages
(``messages``), ``--set`` overrides (``overrides``), and TOML files and the case hash (``files``).

A case is read from TOML, ``--set KEY=VALUE`` overrides are applied, and the result is validated
into a frozen :class:`Case`.  The core reads only :class:`Case` objects, never raw dictionaries.
All quantities are SI (m, kg, s, rad, N, Pa).  Node numbers are 1-based as in the paper; array
indices in key paths such as ``unbalance.0.mass`` are 0-based.  Every problem is reported as one
:class:`~rotorsweep.errors.CaseError` naming the key.
"""

from .files import case_from_dict, case_hash, case_to_dict, case_to_toml, load_case, read_toml
from .keys import key_unit, value_text
from .overrides import apply_overrides
from .schema import (
    BEARING_COEFFICIENTS,
    Bearing,
    Case,
    Disk,
    Drive,
    Material,
    ModelOptions,
    ModesSettings,
    ResponseSettings,
    RunSettings,
    Shaft,
    ShaftSection,
    Unbalance,
    VerdictThresholds,
)

__all__ = [
    "BEARING_COEFFICIENTS", "Bearing", "Case", "Disk", "Drive", "Material", "ModelOptions", "ModesSettings",
    "ResponseSettings", "RunSettings", "Shaft", "ShaftSection", "Unbalance", "VerdictThresholds", "apply_overrides",
    "case_from_dict", "case_hash", "case_to_dict", "case_to_toml", "key_unit", "load_case", "read_toml", "value_text",
]
