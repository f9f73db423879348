"""Statement structure, operator precedence and source positions of the syntax tree."""

from __future__ import annotations

import pytest

from modesim.errors import SourcePos
from modesim.language.parser import parse_script
from modesim.language.syntax import (
    Arg,
    Array,
    Binary,
    Call,
    CommandStmt,
    ElementStmt,
    Name,
    Number,
    Unary,
    expr_text,
    walk,
)


def value_of(expr_src: str):
    return parse_script(f"l l1 P={expr_src}\n").statements[0].args[0].value


def test_element_statement_kind_name_positional_then_keyword():
    (stmt,) = parse_script("s s1 l1.p1 m1.p1 L=1 nr=1.44\n").statements
    assert isinstance(stmt, ElementStmt)
    assert (stmt.kind, stmt.name) == ("s", "s1")
    assert [a.key for a in stmt.args] == [None, None, "L", "nr"]
    assert [expr_text(a.value) for a in stmt.args] == ["l1.p1", "m1.p1", "1", "1.44"]


def test_element_without_arguments():
    (stmt,) = parse_script("nothing n1\n").statements
    assert stmt.args == () and stmt.pos == SourcePos("<string>", 1, 1, 1, 11)


def test_command_with_positional_keyword_and_trailing_comma():
    (cmd,) = parse_script("modes(even, maxtem=4,)\n").statements
    assert isinstance(cmd, CommandStmt) and cmd.name == "modes"
    assert [a.key for a in cmd.args] == [None, "maxtem"]


def test_command_without_arguments():
    (cmd,) = parse_script("noxaxis()\n").statements
    assert cmd.args == () and cmd.pos == SourcePos("<string>", 1, 1, 1, 10)


@pytest.mark.parametrize(
    ("src", "text"),
    [
        ("1+2*3", "(1+(2*3))"),
        ("1-2-3", "((1-2)-3)"),
        ("8/4/2", "((8/4)/2)"),
        ("7//2*3", "((7//2)*3)"),
        ("2**3**2", "(2**(3**2))"),
        ("-2**2", "-(2**2)"),
        ("2**-1", "(2**-1)"),
        ("(1+2)*3", "((1+2)*3)"),
        ("--1", "--1"),
        ("+1", "+1"),
        ("abs(-3)", "abs(-3)"),
        ("arctan2(1,2)", "arctan2(1, 2)"),
        ("1-m1.T", "(1-m1.T)"),
    ],
)
def test_operator_precedence_and_associativity(src, text):
    assert expr_text(value_of(src)) == text


def test_nested_arrays_and_empty_array():
    (cmd,) = parse_script("modes([[0, 0], [1, 0]], include=[])\n").statements
    outer = cmd.args[0].value
    assert isinstance(outer, Array) and all(isinstance(i, Array) for i in outer.items)
    assert cmd.args[1].value.items == ()


def test_array_with_expressions():
    rc = parse_script("m m1 Rc=[-2*1.5,x+1]\n").statements[0].args[0].value
    assert expr_text(rc) == "[(-2*1.5), (x+1)]"


def test_positions_of_statement_argument_key_and_value():
    script = parse_script("l l1\nm m1 R=0.99 T=1-m1.R\n", "lay.kat")
    stmt = script.statements[1]
    assert stmt.pos == SourcePos("lay.kat", 2, 1, 2, 21)
    assert stmt.kind_pos == SourcePos("lay.kat", 2, 1, 2, 2)
    assert stmt.name_pos == SourcePos("lay.kat", 2, 3, 2, 5)
    r, t = stmt.args
    assert r.pos == SourcePos("lay.kat", 2, 6, 2, 12)
    assert r.key_pos == SourcePos("lay.kat", 2, 6, 2, 7)
    assert r.value.pos == SourcePos("lay.kat", 2, 8, 2, 12)
    # The reference inside the expression keeps its own span.
    ref = t.value.right
    assert isinstance(ref, Name) and ref.pos == SourcePos("lay.kat", 2, 17, 2, 21)


def test_every_expression_node_has_a_position():
    script = parse_script("m m1 R=sqrt(abs(-x**2+[1,2]*3))/2 T=0.1\n")
    count = 0
    for stmt in script.statements:
        for arg in stmt.args:
            assert isinstance(arg, Arg) and arg.pos is not None
            for node in walk(arg.value):
                assert isinstance(node.pos, SourcePos)
                assert node.pos.line == 1 and node.pos.end_column > node.pos.column
                count += 1
    assert count > 8


def test_walk_visits_calls_arrays_and_operators():
    expr = value_of("f(1,[2,-3])+4")
    kinds = [type(e) for e in walk(expr)]
    assert kinds.count(Number) == 4
    assert Call in kinds and Array in kinds and Unary in kinds and Binary in kinds


def test_script_keeps_source_and_filename():
    script = parse_script("l l1\n", "x.kat")
    assert script.filename == "x.kat" and script.source == "l l1\n"
