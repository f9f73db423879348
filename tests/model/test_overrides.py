"""Model.with_overrides: new values re-evaluate every dependent expression (and
gauss q), the original model is untouched, bad targets and values are errors."""

from __future__ import annotations

import math

import pytest

from modesim.api import parse
from modesim.errors import ModesimError

LAYOUT = """\
var Lc 2
l l1 P=1
m ITM T=0.1 L=0 Rc=-Lc
m ETM T=1-ETM.R R=0.99 Rc=[Lc, 2*Lc]
s cav ITM.p2 ETM.p1 L=Lc nr=1
s s0 l1.p1 ITM.p1 L=1 nr=1.5
gauss g1 ITM.p1.i w0=1m z=0
pd1 P1 ITM.p1.o f=10M phase=Lc*10
"""


@pytest.fixture(scope="module")
def model():
    return parse(LAYOUT)


def test_var_override_propagates_to_every_dependent(model):
    new = model.with_overrides({"Lc": 3})
    c = new.components
    assert new.variables["Lc"] == 3.0
    assert (c["ITM"].params["Rcx"], c["cav"].params["L"]) == (-3.0, 3.0)
    assert (c["ETM"].params["Rcx"], c["ETM"].params["Rcy"]) == (3.0, 6.0)
    assert new.detectors["P1"].params["phase"] == 30.0
    # The original is unchanged.
    assert model.components["cav"].params["L"] == 2.0


def test_alias_spellings_of_a_var(model):
    for key in ("Lc", "&Lc", "Lc.value"):
        assert model.with_overrides({key: 5}).components["cav"].params["L"] == 5.0


def test_overriding_a_given_reflectivity_recompletes_the_others(model):
    new = model.with_overrides({"ITM.T": 0.2})
    assert new.components["ITM"].params["R"] == pytest.approx(0.8, abs=1e-15)
    new = model.with_overrides({"ETM.R": 0.9})
    assert new.components["ETM"].params["T"] == pytest.approx(0.1, abs=1e-15)


def test_overriding_rc_or_one_plane(model):
    new = model.with_overrides({"ITM.Rc": -5})
    assert (new.components["ITM"].params["Rcx"], new.components["ITM"].params["Rcy"]) == (-5, -5)
    new = model.with_overrides({"ETM.Rcy": 9})
    p = new.components["ETM"].params
    assert (p["Rcx"], p["Rcy"], p["Rc"]) == (2.0, 9.0, (2.0, 9.0))


def test_overrides_stay_fixed_in_later_overrides(model):
    new = model.with_overrides({"cav.L": 10}).with_overrides({"Lc": 4})
    assert new.components["cav"].params["L"] == 10.0
    assert new.components["ITM"].params["Rcx"] == -4.0


def test_wavelength_and_index_overrides_change_gauss_q(model):
    zr0 = model.gauss["g1"].qx.imag
    assert zr0 == pytest.approx(math.pi * 1e-6 * 1.5 / 1064e-9, rel=1e-15)
    assert model.with_overrides({"lambda0": 532e-9}).gauss["g1"].qx.imag == pytest.approx(
        2 * zr0, rel=1e-15
    )
    assert model.with_overrides({"s0.nr": 1.0}).gauss["g1"].qx.imag == pytest.approx(
        zr0 / 1.5, rel=1e-15
    )


def test_empty_override_returns_the_same_model(model):
    assert model.with_overrides({}) is model


def test_unknown_target_is_an_error_with_a_suggestion(model):
    with pytest.raises(ModesimError) as info:
        model.with_overrides({"ITM.Tx": 0.1})
    d = info.value.diagnostics[0]
    assert d.message == "unknown parameter 'ITM.Tx'" and d.suggestion == "did you mean 'ITM.T'?"


def test_out_of_range_value_names_the_override(model):
    with pytest.raises(ModesimError) as info:
        model.with_overrides({"ITM.T": 1.5})
    d = info.value.diagnostics[0]
    assert "'T' = 1.5 must be in [0, 1]" in d.message
    assert "with overrides ITM.T=1.5" in d.message
    assert d.pos.line == 3


def test_overriding_a_given_loss_recompletes_the_derived_reflectivity(model):
    # ITM gives T and L: R follows.
    assert model.with_overrides({"ITM.L": 0.5}).components["ITM"].params["R"] == 0.4


def test_override_of_a_derived_value_breaking_the_sum_is_reported(model):
    with pytest.raises(ModesimError) as info:
        model.with_overrides({"ITM.R": 0.5})
    assert "R + T + L = 0.6, not 1" in info.value.diagnostics[0].message


def test_non_numeric_override_is_an_error(model):
    with pytest.raises(ModesimError) as info:
        model.with_overrides({"Lc": "abc"})
    assert "is not a number" in info.value.diagnostics[0].message


def test_parameter_units_come_from_the_declarations_and_var_units():
    from modesim.api import parse

    m = parse('var D 0.001 units="1/m"\nvar E 2\nl L0 P=E\nm M1 phi=3\n')
    assert m.parameter_unit("D") == "1/m"
    assert m.parameter_unit("E") == ""
    assert m.parameter_unit("L0.P") == "W"
    assert m.parameter_unit("M1.phi") == "deg"
    assert m.parameter_value("M1.phi") == 3
