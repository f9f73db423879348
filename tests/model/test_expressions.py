"""modesim's expression evaluator (functions, constants, errors) and the
dependency ordering of parameter expressions (topological order, cycles)."""

from __future__ import annotations

import cmath
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from modesim.language.parser import parse_script
from modesim.model.expressions import (
    C0,
    EvalError,
    dependency_order,
    evaluate,
    references,
)


def expr(src: str):
    return parse_script(f"l l1 P={src}\n").statements[0].args[0].value


def ev(src: str, env: dict | None = None):
    env = env or {}
    return evaluate(expr(src), lambda nm: env[nm.name])


@pytest.mark.parametrize(
    ("src", "value"),
    [
        ("1+2*3", 7),
        ("7//2", 3),
        ("-7//2", -4),
        ("7/2", 3.5),
        ("2**10", 1024),
        ("2**-1", 0.5),
        ("-2**2", -4),
        ("(1+2)*3", 9),
        ("10M/2", 5e6),
        ("abs(-3.5)", 3.5),
        ("sqrt(16)", 4.0),
        ("exp(0)", 1.0),
        ("log(exp(2))", 2.0),
        ("sin(0)", 0.0),
        ("cos(0)", 1.0),
        ("tan(0)", 0.0),
        ("arcsin(1)", math.pi / 2),
        ("arccos(1)", 0.0),
        ("arctan(1)", math.pi / 4),
        ("arctan2(1,-1)", 3 * math.pi / 4),
        ("deg2rad(180)", math.pi),
        ("rad2deg(pi)", 180.0),
        ("real(3+4j)", 3.0),
        ("imag(3+4j)", 4.0),
        ("conj(3+4j)", 3 - 4j),
        ("abs(3+4j)", 5.0),
        ("c0", C0),
        ("pi", math.pi),
        ("-inf", -math.inf),
        ("2*pi*1M", 2 * math.pi * 1e6),
    ],
)
def test_arithmetic_functions_and_constants(src, value):
    assert ev(src) == pytest.approx(value, rel=1e-15, abs=1e-15)


def test_speed_of_light_is_exact():
    assert C0 == 299_792_458.0


def test_real_functions_leave_their_domain_into_complex_numbers():
    assert ev("sqrt(-4)") == 2j
    assert ev("arcsin(2)") == cmath.asin(2)
    assert ev("log(-1)") == pytest.approx(1j * math.pi, rel=1e-15)


def test_none_true_false_literals():
    assert ev("none") is None
    assert ev("true") is True and ev("False") is False


def test_names_are_resolved_by_the_caller():
    assert ev("2*x+m1.R", {"x": 3, "m1.R": 0.5}) == 6.5


def test_arrays_evaluate_to_tuples():
    assert ev("[1, 2*3]") == (1, 6)


@pytest.mark.parametrize(
    ("src", "message", "col"),
    [
        ("1/0", "division by zero", 8),
        ("1//0", "division by zero", 8),
        ("0**-1", "division by zero", 8),
        ("10.0**1000", "numeric overflow", 8),
        ("exp(1000)", "exp(): numeric overflow", 8),
        ("log(0)", "log(): log of zero", 8),
        ("foo(1)", "unknown function 'foo'", 8),
        ("sqrt(1,2)", "sqrt() takes 1 argument, got 2", 8),
        ("arctan2(1)", "arctan2() takes 2 arguments, got 1", 8),
        ("1+none", "'+' needs a number, got none", 10),
        ("-[1,2]", "unary '-' needs a number, got an array", 8),
        ("sqrt('a')", "sqrt() needs a number, got a string", 13),
        ("(1j)//2", "'//' is not defined for complex numbers", 8),
        ("arctan2(1j,1)", "arctan2(): arctan2 takes real arguments", 8),
    ],
)
def test_evaluation_errors_point_at_the_offending_subexpression(src, message, col):
    with pytest.raises(EvalError) as info:
        ev(src)
    d = info.value.diagnostic
    assert d.message == message
    assert (d.pos.line, d.pos.column) == (1, col)


def test_unknown_function_suggests_a_close_name():
    with pytest.raises(EvalError) as info:
        ev("sqr(2)")
    assert info.value.diagnostic.suggestion == "did you mean 'sqrt'?"


def test_references_lists_non_constant_names_in_order():
    names = [n.name for n in references(expr("a+sqrt(b.c*pi)-[d,inf]"))]
    assert names == ["a", "b.c", "d"]


def test_dependency_order_puts_dependencies_first():
    deps = {"a": ["b", "c"], "b": ["c"], "c": [], "d": ["a"], "e": ["unknown"]}
    order, cycles = dependency_order(deps)
    assert cycles == []
    assert sorted(order) == sorted(deps)
    for k, ds in deps.items():
        for d in ds:
            if d in deps:
                assert order.index(d) < order.index(k)


@pytest.mark.parametrize(
    ("deps", "cycle"),
    [
        ({"a": ["a"]}, ["a", "a"]),
        ({"a": ["b"], "b": ["a"]}, ["a", "b", "a"]),
        ({"x": [], "a": ["b"], "b": ["c"], "c": ["a", "x"]}, ["a", "b", "c", "a"]),
    ],
)
def test_cycles_are_named_as_closed_paths_from_the_first_declared(deps, cycle):
    order, cycles = dependency_order(deps)
    assert cycles == [cycle]
    assert all(k not in order for k in cycle)


def test_two_separate_cycles_are_both_reported_and_the_rest_is_ordered():
    deps = {"a": ["b"], "b": ["a"], "c": [], "d": ["e"], "e": ["d"], "f": ["c"]}
    order, cycles = dependency_order(deps)
    assert sorted(map(tuple, cycles)) == [("a", "b", "a"), ("d", "e", "d")]
    assert order == ("c", "f")


@pytest.mark.slow
def test_long_chains_do_not_hit_the_recursion_limit():
    n = 20_000
    deps = {f"k{i}": [f"k{i + 1}"] if i + 1 < n else [] for i in range(n)}
    order, cycles = dependency_order(deps)
    assert cycles == [] and order[0] == f"k{n - 1}" and order[-1] == "k0"


# ----------------------------------------------------------------- property test

_numbers = st.one_of(
    st.integers(min_value=0, max_value=1000).map(str),
    st.floats(min_value=0.001, max_value=1e3, allow_nan=False).map(lambda x: f"{x:.6g}"),
)


def _combine(children):
    binary = st.tuples(children, st.sampled_from(["+", "-", "*", "/"]), children).map(
        lambda t: f"({t[0]}{t[1]}{t[2]})"
    )
    unary = children.map(lambda c: f"-{c}")
    return st.one_of(binary, unary)


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(st.recursive(_numbers, _combine, max_leaves=12))
def test_arithmetic_agrees_with_python_semantics(text):
    # Python's own arithmetic is the oracle here (the evaluator never uses eval).
    try:
        expected = eval(text, {"__builtins__": {}})
    except ZeroDivisionError:
        with pytest.raises(EvalError, match="division by zero"):
            ev(text)
        return
    assert ev(text) == pytest.approx(expected, rel=1e-12, abs=1e-300)
