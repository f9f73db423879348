"""Syntax errors: each kind reported with its message, line, column and a hint,
all of a file's errors at once, and formatted with the source line and a caret."""

from __future__ import annotations

import pytest

from modesim.errors import ModesimError
from modesim.language.parser import parse_script


def errors(text: str) -> list:
    with pytest.raises(ModesimError) as info:
        parse_script(text, "bad.kat")
    return list(info.value.diagnostics)


def one_error(text: str):
    (d,) = errors(text)
    assert d.pos.file == "bad.kat"
    return d


@pytest.mark.parametrize(
    ("text", "line", "col", "message", "hint"),
    [
        ("l l1\nl l2 P=$3\n", 2, 8, "unexpected character '$'", "names start with a letter"),
        ("l l1 P=1; l l2\n", 1, 9, "unexpected character ';'", "own line"),
        ("m m1 R='abc\n", 1, 8, "unexpected character '''", "close the string"),
        ("l l2 1 - 1\n", 1, 9, "unexpected space inside an expression", "parentheses"),
        ("xaxis (m1.phi, lin, 0, 1, 10)\n", 1, 7, "space between 'xaxis' and '('", "no space"),
        ("laser\n", 1, 1, "'laser' needs a name", "'laser l1'"),
        ("noxaxis\n", 1, 1, "'noxaxis' is a command and needs parentheses", "noxaxis(...)"),
        ("mirorr\n", 1, 1, "'mirorr' is not an element or a command", "did you mean 'mirror'"),
        ("m m1 R=\n", 1, 8, "missing value after '='", "key=value"),
        ("l l1 P=1mm\n", 1, 9, "unexpected name 'mm' directly after 'P=1'", "SI suffix"),
        ("xaxis(m1.phi lin)\n", 1, 14, "unexpected name 'lin'", "separate the arguments"),
        ("m m1 Rc=[1, 2\n", 1, 9, "'[' is never closed", "add the matching ']'"),
        ("m m1 R=0.5)\n", 1, 11, "unmatched ')'", "remove it"),
        ("m m1 Rc=[1, 2)\n", 1, 14, "')' does not close the '[' opened at line 1, column 9", "]"),
        ("modes(maxtem=3,,)\n", 1, 16, "unexpected ','", None),
        ("=3\n", 1, 1, "unexpected '='", None),
        ("l l1 P=(1 +)\n", 1, 12, "unexpected ')'", None),
    ],
)
def test_syntax_error_message_line_and_column(text, line, col, message, hint):
    d = one_error(text)
    assert (d.pos.line, d.pos.column) == (line, col)
    assert d.message.startswith(message)
    if hint is None:
        return
    assert d.suggestion is not None and hint in d.suggestion


def test_expected_tokens_are_listed_in_plain_words():
    d = one_error("l l2 P=1 -\n")
    assert d.message == (
        "unexpected end of line; expected '(', '[', a name, a number, a string, '+' or '-'"
    )


def test_every_statement_with_a_syntax_error_is_reported():
    diags = errors("l l1\nl l2 P=1 -\nm m1 R=(1\n  -0.1) T=0.1\nmodes(maxtem=3,,)\nl l3 P=$\n")
    assert [(d.pos.line, d.pos.column) for d in diags] == [(2, 11), (5, 16), (6, 8)]


def test_unclosed_bracket_points_at_the_opener():
    # The newline inside the open '(' does not end the statement, so the parser
    # fails on line 3; the message names the bracket left open on line 2.
    diags = errors("l l1\nxaxis(m1.phi, lin, 0, 1, 10\nl l2\nl l3\n")
    assert [(d.pos.line, d.pos.column, d.message) for d in diags] == [
        (2, 6, "'(' is not closed before line 3")
    ]
    assert "')'" in diags[0].suggestion


def test_format_shows_file_line_col_source_line_caret_and_hint():
    with pytest.raises(ModesimError) as info:
        parse_script("l l1\nl l2 P=1mm\n", "bad.kat")
    text = info.value.format()
    assert text.splitlines() == [
        "bad.kat:2:9: unexpected name 'mm' directly after 'P=1'",
        "    l l2 P=1mm",
        "            ^^",
        "  hint: separate arguments with a space; a number takes at most one SI suffix "
        "(p n u m k M G T) and no unit",
    ]
