"""The case keys of the beam element: shaft.beam, material.shear_modulus and material.poisson_ratio."""

import re
import tomllib

import pytest

from rotors import paper_dict
from rotorsweep.errors import CaseError
from rotorsweep.rotor.case import case_from_dict, case_to_toml


def timoshenko(**material) -> dict:
    case = paper_dict()
    case["shaft"]["beam"] = "timoshenko"
    case["material"].update(material)
    case["model"]["order"] = 2
    return case


def test_euler_bernoulli_is_the_default_and_only_another_beam_is_written_out():
    """The resolved case leaves the default beam out, so cases written before the key hash as they did."""
    case = case_from_dict(paper_dict())
    assert case.shaft.beam == "euler-bernoulli"
    assert "beam" not in case_to_toml(case)
    data = paper_dict()
    data["shaft"]["beam"] = "timoshenko"
    data["material"]["poisson_ratio"] = 0.33
    data["model"] = {"order": 2}
    timoshenko = case_from_dict(data)
    assert 'beam = "timoshenko"' in case_to_toml(timoshenko)
    assert case_from_dict(tomllib.loads(case_to_toml(timoshenko))) == timoshenko


@pytest.mark.parametrize("given, shear, poisson", [
    ({"poisson_ratio": 0.25}, 70e9 / 2.5, 0.25),
    ({"shear_modulus": 28e9}, 28e9, 70e9 / 56e9 - 1.0),
    ({"shear_modulus": 28e9, "poisson_ratio": 0.25}, 28e9, 0.25),
])
def test_shear_modulus_and_poisson_ratio_derive_each_other(given, shear, poisson):
    material = case_from_dict(timoshenko(**given)).material
    assert material.resolved_shear_modulus() == pytest.approx(shear, rel=1e-12)
    assert material.resolved_poisson_ratio() == pytest.approx(poisson, rel=1e-12)


@pytest.mark.parametrize("given, message", [
    ({"shear_modulus": 26e9, "poisson_ratio": 0.3}, "material: shear_modulus = 26000000000.0 Pa and poisson_ratio = 0.3 "
                                                   "disagree: E / (2 (1 + nu)) = 26923076923.076923 Pa; give one of them"),
    ({"shear_modulus": 20e9}, "material: shear_modulus = 20000000000.0 Pa gives poisson_ratio = E / (2 G) - 1 = 0.75: "
                              "expected E / 3 < G <= E / 2"),
    ({"poisson_ratio": 0.5}, "material.poisson_ratio = 0.5 is not allowed: expected a finite number >= 0 and < 0.5"),
    ({"shear_modulus": -1.0}, "material.shear_modulus = -1.0 is not allowed"),
])
def test_bad_shear_properties_are_one_line_errors(given, message):
    with pytest.raises(CaseError, match=re.escape(message)):
        case_from_dict(timoshenko(**given))


def test_timoshenko_needs_a_shear_modulus():
    with pytest.raises(CaseError, match=re.escape(
            'shaft.beam = "timoshenko" needs material.shear_modulus (Pa) or material.poisson_ratio')):
        case_from_dict(timoshenko())


def test_timoshenko_at_order_4_is_refused_with_the_reason():
    case = timoshenko(poisson_ratio=0.33)
    case["model"]["order"] = 4
    with pytest.raises(CaseError, match=re.escape('shaft.beam = "timoshenko" needs model.order = 2, not 4: the order-4 '
                                                  "stretching and inertia terms are derived for Euler-Bernoulli")):
        case_from_dict(case)


def test_unknown_beam_names_the_choices():
    case = paper_dict()
    case["shaft"]["beam"] = "rayleigh"
    with pytest.raises(CaseError, match=re.escape(
            'shaft.beam = "rayleigh" is not allowed: expected "euler-bernoulli" or "timoshenko"')):
        case_from_dict(case)
