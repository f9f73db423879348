"""How the parser is put together: the grammar is package data, lark is used
through its public API only, the tokens are complete lark tokens, the syntax nodes
built on the fast path equal their constructors', and a syntax error before a bad
character is the one reported."""

from __future__ import annotations

import ast
from dataclasses import fields, is_dataclass
from importlib.resources import files
from pathlib import Path

import lark
import pytest

from modesim.errors import ModesimError, SourcePos
from modesim.language import parser
from modesim.language.parser import grammar_text, parse_script, tokenize

REPO = Path(__file__).resolve().parents[2]
PARSER_SOURCE = Path(parser.__file__).read_text(encoding="utf-8")


def test_the_grammar_is_read_from_the_package_data():
    assert grammar_text() == files("modesim.grammars").joinpath("modesim.lark").read_text()
    # ... which is grammars/modesim.lark of the repository (editable install here).
    assert grammar_text() == (REPO / "grammars" / "modesim.lark").read_text(encoding="utf-8")


def test_only_public_lark_modules_and_names_are_imported():
    imported = {}
    for node in ast.walk(ast.parse(PARSER_SOURCE)):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("lark"):
            imported[node.module] = {a.name for a in node.names}
        elif isinstance(node, ast.Import):
            assert not any(a.name.startswith("lark") for a in node.names)
    assert set(imported) <= {"lark", "lark.exceptions", "lark.lexer"}
    assert not any(name.startswith("_") for names in imported.values() for name in names)


@pytest.mark.parametrize("internal", [".parser.parser", "parse_table", "lalr_analysis", "Shift"])
def test_lark_internals_are_not_used(internal):
    assert internal not in PARSER_SOURCE


def test_the_parser_is_lark_lalr_with_the_custom_lexer():
    lk = parser._lark()
    assert isinstance(lk, lark.Lark)
    assert lk.options.parser == "lalr"
    assert lk.options.lexer is parser._KatScriptLexer


def test_tokens_are_complete_lark_tokens():
    text = "m m1 R=0.9 Rc=[1, 2]\n\nxaxis(m1.phi,\n  lin, 0, 1, 10)  # scan\n"
    toks = list(tokenize(text, "t.kat"))
    assert all(isinstance(t, lark.Token) for t in toks)
    for t in toks:
        assert t.value == str(t) and t.file == "t.kat" and t.end_line == t.line
        if t.start_pos is not None:  # a token of the text (not the added final _NL)
            assert text[t.start_pos : t.end_pos] == t.value
            line_start = text.rfind("\n", 0, t.start_pos) + 1
            assert t.column == t.start_pos - line_start + 1
            assert t.line == text.count("\n", 0, t.start_pos) + 1
    assert [t.type for t in toks][-1] == "_NL"


def _nodes(obj):
    """Every dataclass instance reachable from obj (statements, args, expressions,
    positions)."""
    stack = [obj]
    while stack:
        o = stack.pop()
        if isinstance(o, tuple | list):
            stack.extend(o)
        elif is_dataclass(o) and not isinstance(o, type):
            yield o
            stack.extend(getattr(o, f.name) for f in fields(o))


def test_nodes_built_on_the_fast_path_equal_their_constructors():
    script = parse_script(
        "var v 1\n"
        "m m1 R=0.9-v*1m T=(1-m1.R)/2 Rc=[-2.5, +3, 2**-1] phi=sqrt(2)//1 &v\n"
        "l l1 P=1 f='x'\n"
        "xaxis(m1.phi, lin, -10, 10, 100,)\n",
        "f.kat",
    )
    kinds = set()
    for node in _nodes(script.statements):
        kinds.add(type(node).__name__)
        # every field set, nothing else, and equal to the constructor's result
        assert set(vars(node)) == {f.name for f in fields(node)}
        assert node == type(node)(**vars(node))
        if isinstance(node, SourcePos):
            assert node.file == "f.kat"
    assert kinds >= {
        "ElementStmt", "CommandStmt", "Arg", "Number", "Name", "String", "Array",
        "Unary", "Binary", "Call", "SourcePos",
    }  # fmt: skip


def test_a_syntax_error_before_a_bad_character_is_reported_first():
    # The lexer runs ahead of the parser but raises where a lazy lexer would.
    with pytest.raises(ModesimError) as info:
        parse_script("l l1 P=(1 +) $\n", "bad.kat")
    (d,) = info.value.diagnostics
    assert d.message.startswith("unexpected ')'") and d.pos.column == 12
    with pytest.raises(ModesimError) as info:
        parse_script("l l1 P=$ (1 +)\n", "bad.kat")
    (d,) = info.value.diagnostics
    assert d.message == "unexpected character '$'" and d.pos.column == 8


def test_parses_in_other_threads_keep_their_own_file_names():
    from concurrent.futures import ThreadPoolExecutor

    def names(i: int) -> set[str]:
        script = parse_script("l l1 P=1\nm m1 R=0.5\n" * 50, f"f{i}.kat")
        return {n.file for n in _nodes(script.statements) if isinstance(n, SourcePos)}

    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(names, range(8)))
    assert results == [{f"f{i}.kat"} for i in range(8)]
