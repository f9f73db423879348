"""The builder's passes as modules: a component type's plan (its rules and slot order),
the parameter program behind Model.with_overrides (of the model's own class), a model
assembled by hand, and the layering (core.py imports nothing from the builder)."""

from __future__ import annotations

import ast
import dataclasses
import math
from pathlib import Path

import pytest

from modesim.api import parse
from modesim.components import component_type
from modesim.errors import ModesimError
from modesim.model import core
from modesim.model.core import Component, Model
from modesim.model.plans import component_plan

MIRROR = component_type("mirror")


def _slot_names(given: set[str]) -> list[str]:
    return [p.name for p, _ in component_plan(MIRROR, frozenset(given)).slots]


@pytest.mark.parametrize(
    ("given", "order"),
    [
        (set(), ["phi", "Rc", "xbeta", "ybeta", "R", "T", "L", "Rcx", "Rcy"]),
        ({"T"}, ["phi", "Rc", "xbeta", "ybeta", "R", "T", "L", "Rcx", "Rcy"]),
        ({"T", "L"}, ["phi", "Rc", "xbeta", "ybeta", "T", "L", "R", "Rcx", "Rcy"]),
        ({"R", "T", "L"}, ["phi", "Rc", "xbeta", "ybeta", "R", "T", "L", "Rcx", "Rcy"]),
    ],
)
def test_a_mirror_plan_puts_its_own_parameters_first_and_the_derived_last(given, order):
    assert _slot_names(given) == order


def test_a_plan_is_worked_out_once_per_kind_and_given_arguments():
    assert component_plan(MIRROR, frozenset({"R", "T"})) is component_plan(
        MIRROR, frozenset({"T", "R"})
    )
    plan = component_plan(MIRROR, frozenset({"R", "T"}))
    assert plan.targets == {"L", "Rcx", "Rcy"}
    assert [r.target for r in plan.added] == ["Rcx", "Rcy"]
    # A derived L is range-checked with the sum, not on its own.
    assert plan.relaxed == {"L"}
    assert plan.relaxed_with(frozenset({"L"})) == frozenset()


def test_a_cycle_through_a_derivable_parameter_is_named_from_the_plain_one():
    with pytest.raises(ModesimError) as exc:
        parse("l l1\nm m1 R=1-m1.phi phi=m1.R T=0.1\ns s1 l1.p1 m1.p1\n")
    messages = [d.message for d in exc.value.diagnostics]
    assert "dependency cycle: m1.phi -> m1.R -> m1.phi" in messages


def test_a_beamsplitter_plane_is_a_word_not_a_parameter_slot():
    model = parse("l l1\nbs b1 R=0.5 T=0.5 plane=yz\ns s1 l1.p1 b1.p1\n")
    assert model.components["b1"].params["plane"] == "yz"
    with pytest.raises(ModesimError, match=r"unknown parameter 'b1\.plane'"):
        model.with_overrides({"b1.plane": 1})


def test_a_mirror_whose_derived_curvature_is_zero_reports_both_planes_at_rc():
    with pytest.raises(ModesimError) as exc:
        parse("l l1\nm m1 R=0.5 T=0.5 Rc=0\ns s1 l1.p1 m1.p1\n")
    found = [(d.message, d.pos.column) for d in exc.value.diagnostics]
    assert found == [
        ("mirror 'm1': 'Rc' = 0 m must be != 0 m", 21),
        ("mirror 'm1': 'Rcx' = 0 m must be != 0 m", 21),
        ("mirror 'm1': 'Rcy' = 0 m must be != 0 m", 21),
    ]


@dataclasses.dataclass(frozen=True)
class _TaggedModel(Model):
    tag: str = "mine"


def test_overrides_keep_the_class_and_fields_of_a_model_subclass():
    built = parse("var x 2\nl l1 P=x\nm m1 R=0.5 T=0.5\ns s1 l1.p1 m1.p1 L=x\n")
    fields = {f.name: getattr(built, f.name) for f in dataclasses.fields(Model)}
    tagged = _TaggedModel(**fields, tag="kept")
    new = tagged.with_overrides({"x": 3})
    assert type(new) is _TaggedModel
    assert new.tag == "kept"
    assert new.components["s1"].params["L"] == 3.0
    assert new.parameter_value("l1.P") == 3.0


def test_a_model_assembled_by_hand_answers_from_its_own_values():
    m1 = Component("m1", "mirror", ("p1", "p2"), {"R": 0.9, "T": 0.1, "phi": 10.0})
    model = Model(components={"m1": m1}, links=(), variables={"x": 1.5}, lambda0=1.55e-6)
    assert model.parameter_value("m1.phi") == 10.0
    assert model.parameter_value("x") == 1.5
    assert model.parameter_value("lambda0") == 1.55e-6
    assert model.parameter_unit("m1.phi") == "deg"
    assert model.parameter_unit("lambda0") == "m"
    assert model.with_overrides({}) is model
    with pytest.raises(ModesimError, match=r"did you mean 'm1\.phi'"):
        model.parameter_value("m1.ph")
    with pytest.raises(ModesimError, match="not built from a layout"):
        model.with_overrides({"m1.phi": 0})


def test_the_program_answers_for_a_built_model():
    model = parse('var D 0.25 units="1/m"\nl l1 P=2*D\n')
    assert model.parameter_value("&D") == 0.25
    assert model.parameter_unit("D") == "1/m"
    assert model.parameter_unit("l1.P") == "W"
    assert math.isclose(model.with_overrides({"D": 1}).components["l1"].params["P"], 2.0)


def test_core_imports_nothing_from_the_builder_even_inside_functions():
    tree = ast.parse(Path(core.__file__).read_text())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            imported.add(node.module)
        elif isinstance(node, ast.Import):
            imported.update(a.name for a in node.names)
    assert not {m for m in imported if m.startswith("modesim.model")}


def test_no_module_of_the_model_is_over_800_lines():
    folder = Path(core.__file__).parent
    sizes = {p.name: len(p.read_text().splitlines()) for p in folder.glob("*.py")}
    assert max(sizes.values()) <= 800, sizes
