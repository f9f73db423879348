"""Long layouts are parsed in two parts (a leading block, then the rest): a file full of
errors is refused on the errors of its first lines, without reading on, and every
other file gives the same syntax tree, model and errors as when parsed whole."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from modesim.errors import ModesimError
from modesim.language.checks import LEADING_BLOCK_LINES, MAX_ERRORS, leading_block
from modesim.language.parser import parse_rest, parse_script
from modesim.model.build import build_model, model_from_text, standalone_problems
from modesim.model.diagnostics import SUGGESTION_LIMIT
from modesim.model.standalone import standalone_statements

ROOT = Path(__file__).resolve().parents[2]
LAYOUTS = sorted((ROOT / "configs").glob("*/*.kat"))


def refused(text: str) -> ModesimError:
    with pytest.raises(ModesimError) as info:
        model_from_text(text, "long.kat")
    return info.value


def chain(n: int, r: str = "0.5", tail: str = "") -> str:
    """A laser and ``n`` mirrors in a row, joined by spaces, a detector at the end."""
    lines = ["laser L0 P=1", "space s0 L0.p1 M0.p1 L=1"]
    for i in range(n):
        lines.append(f"m M{i} R={r} T=0.5")
        if i + 1 < n:
            lines.append(f"space s{i + 1} M{i}.p2 M{i + 1}.p1 L=1")
    lines.append(f"pd P M{n - 1}.p2.o")
    return "\n".join(lines) + "\n" + tail


def test_a_file_full_of_value_errors_is_refused_on_its_first_lines_without_reading_on():
    lines = [f"m M{i} R=2 T=0" for i in range(100_000)]
    # A NUL byte far beyond the first block: parsing the whole file would report it.
    lines[50_000] = "m M50000 R=0.5 T=0.5 # \x00"
    err = refused("\n".join(lines) + "\n")
    assert len(err.diagnostics) == MAX_ERRORS + 1
    assert [d.pos.line for d in err.diagnostics[:MAX_ERRORS]] == list(range(1, MAX_ERRORS + 1))
    assert all("'R' = 2 must be in [0, 1]" in d.message for d in err.diagnostics[:-1])
    note = err.diagnostics[-1]
    assert note.pos is None
    assert f"stopped after {MAX_ERRORS} of the {LEADING_BLOCK_LINES} errors" in note.message
    assert f"the {100_000 - LEADING_BLOCK_LINES} line(s) from line 1001 on" in note.message
    assert "NUL" not in str(err)


@pytest.mark.parametrize(
    ("line", "needle"),
    [
        ("foo F{i} 1", "unknown element 'foo'"),
        ("m M{i} X=0.5", "unknown parameter 'X' of mirror"),
        ("m M1 R=0.5 T=0.5", "duplicate name 'M1'"),
        ("lens f{i} f=0", "'f' = 0 m must be != 0 m"),
        ("var v{i} 1/0", "division by zero"),
        ("m M{i} R=x T=0", "unknown name 'x'"),
        ("m M{i} R=M{i}x.R", "unknown element 'M"),
        ("gauss g{i} L0.p1.o w0=-1 z=0", "'w0' = -1 m must be > 0"),
        ("foo({i}, x)", "unknown command 'foo'"),
        ("m(M{i})", "'m' is an element, not a command"),
        ("s S{i} M.p1 N{i}.p1", "unknown component 'N"),
        ("pd P{i} Q{i}.p1.o", "no component 'Q"),
    ],
)
def test_a_file_full_of_errors_of_one_statement_each_is_refused_early(line, needle):
    text = "".join(line.format(i=i) + "\n" for i in range(5 * LEADING_BLOCK_LINES))
    err = refused(text)
    assert len(err.diagnostics) == MAX_ERRORS + 1
    assert needle in err.diagnostics[1].message
    assert "were not checked" in err.diagnostics[-1].message


@pytest.mark.slow
def test_few_errors_in_the_first_lines_do_not_stop_the_check_of_the_rest():
    n = 2 * LEADING_BLOCK_LINES
    text = chain(n)
    lines = text.splitlines()
    bad = [4, 100, 1500, 3000, len(lines) - 2]  # mirrors in the first block and the rest
    for k in bad:
        lines[k] = lines[k].replace("R=0.5", "R=2")
    err = refused("\n".join(lines) + "\n")
    assert [d.pos.line for d in err.diagnostics] == [k + 1 for k in bad]


@pytest.mark.slow
def test_errors_the_rest_takes_back_do_not_stop_the_check():
    """Forward references: a mirror's R names a variable declared at the end of the file
    (unknown in the first block alone); the file is valid."""
    n = 2 * LEADING_BLOCK_LINES
    model = model_from_text(chain(n, r="x", tail="var x 0.25\n"), "long.kat")
    assert model.components["M0"].params["R"] == 0.25
    assert len(model.components) == 2 * n + 1


@pytest.mark.parametrize(
    ("layout", "alone"),
    [
        # A name declared first by a statement that does not stand alone: the duplicate
        # is reported against it, not the missing parameters of the second.
        ("laser L0 P=1\ncav x L0.p1.o\nad x\n", ["L0"]),
        ("laser L0 P=1\npd x L0.p1.o\nad x\n", ["L0", "x", "x"]),
        ("var x 1\nad x\nm M R=x T=0\n", ["x", "x", "M"]),
        # References: to statements that stand alone, to names declared nowhere, to
        # statements that do not stand alone (or a cycle of them).
        ("var a b\nvar b 2*c\nvar c 1\nm M R=a T=q\n", ["a", "b", "c", "M"]),
        ("var a b\nvar b a\ncav g L0.p1.o\nm M R=g.L\npd P M.p1.o\n", ["a", "b"]),
        # A gauss beam reads the wavelength: it stands alone while no lambda() is set.
        ("laser L0 P=1\ngauss g L0.p1.o w0=-1 z=0\n", ["L0", "g"]),
        ("laser L0 P=1\ngauss g L0.p1.o w0=-1 z=0\nlambda(1u)\n", ["L0"]),
        # Spaces: after a link(), or after a space joining the same component that does
        # not stand alone, the ports they take depend on more than their own line.
        ("laser L0 P=1\ns S L0.p1 M.p1 L=-1\nm M R=2\ns S2 M.p1 X.p1\n", ["L0", "S", "M", "S2"]),
        ("laser L0 P=1\nlink(L0, M)\ns S M.p1 L0.p1\nm M\n", ["L0", "M"]),
        (
            "m M\ns S1 M.p1 G.p1\ns S2 M.p1 L0.p1\nlaser L0\ncav G L0.p1.o\n",
            ["M", "L0"],
        ),
        # link() names the spaces it makes (A_p1__B_p2): a name declared nowhere with
        # '__' may be one of them.
        ("var a x\nlink(L0, M)\n", ["a"]),
        ("var a L0_p1__M_p1.L\nlink(L0, M)\n", []),
    ],
)
def test_statements_stand_alone_when_nothing_else_changes_their_problems(layout, alone):
    script = parse_script(layout)
    assert [st.name for st in standalone_statements(script.statements)] == alone
    whole = set()
    try:
        build_model(script)
    except ModesimError as exc:
        whole = {(d.message, d.pos) for d in exc.diagnostics}
    assert {(d.message, d.pos) for d in standalone_problems(script)} <= whole


def test_a_name_the_rest_of_the_file_declares_is_not_declared_nowhere():
    script = parse_script("var a x\nvar b y\n")
    rest = "m z R=x\n  m x R=0.5\n"
    assert [st.name for st in standalone_statements(script.statements, rest)] == ["b"]
    script = parse_script("var a A_p1__B_p1.L\nvar b y\n")
    assert [st.name for st in standalone_statements(script.statements, "link(A, B)")] == ["b"]


@pytest.mark.slow
def test_a_long_layout_gives_the_model_it_gives_parsed_whole():
    text = chain(LEADING_BLOCK_LINES, tail="modes(maxtem=2)\ngauss g1 L0.p1.o w0=1m z=0\n")
    assert leading_block(text) is not None
    whole = build_model(parse_script(text, "long.kat"), text, "long.kat")
    assert model_from_text(text, "long.kat") == whole
    bom = model_from_text("\ufeff" + text, "long.kat")
    assert bom == whole


@pytest.mark.parametrize("path", LAYOUTS, ids=lambda p: p.name)
def test_the_rest_parsed_after_any_leading_block_completes_the_syntax_tree(path):
    text = path.read_text(encoding="utf-8")
    whole = parse_script(text, path.name)
    n = text.count("\n")
    for lines in sorted({1, 2, *range(3, n + 1, max(1, n // 12))}):
        block = leading_block(text, lines)
        if block is None:
            break
        head = parse_script(block[0], path.name)
        assert parse_rest(head, text) == whole, f"cut after line {block[1] - 1}"


@pytest.mark.slow
def test_syntax_errors_in_the_rest_are_reported_as_for_the_whole_file():
    text = chain(LEADING_BLOCK_LINES)
    lines = text.splitlines()
    lines[1500] += " )"
    lines[1700] = "m M?? R=0.5"
    bad = "\n".join(lines) + "\n"
    with pytest.raises(ModesimError) as whole:
        parse_script(bad, "long.kat")
    err = refused(bad)
    assert err.diagnostics == whole.value.diagnostics
    assert [d.pos.line for d in err.diagnostics] == [1501, 1701]


@pytest.mark.slow
@pytest.mark.parametrize("path", LAYOUTS, ids=lambda p: p.name)
def test_problems_of_standalone_statements_are_problems_of_the_whole_file(path):
    """Each number of a shipped layout's statements that stand alone, broken in turn
    (made 2, -1 or 1e300): what standalone_problems finds, the whole file's build finds
    at the same place, in the same words."""
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    tried = 0
    for stmt in standalone_statements(parse_script(text, path.name).statements):
        for arg in stmt.args:
            p = arg.value.pos
            if p.end_line != p.line or not p.end_column:
                continue
            for hostile in ("2", "-1", "1e300"):
                line = lines[p.line - 1]
                broken = line[: p.column - 1] + hostile + line[p.end_column - 1 :]
                new = "\n".join([*lines[: p.line - 1], broken, *lines[p.line :]]) + "\n"
                try:
                    tree = parse_script(new, path.name)
                except ModesimError:
                    continue
                alone = standalone_problems(tree)
                try:
                    build_model(tree)
                    whole = set()
                except ModesimError as exc:
                    whole = {(d.message, d.pos) for d in exc.diagnostics}
                for d in alone:
                    assert (d.message, d.pos) in whole, d.format(new)
                tried += bool(alone)
    assert tried > 0  # every layout has a laser, whose P=-1 is refused alone


def test_suggestions_are_searched_for_the_first_problems_only():
    """Each 'did you mean' compares a word with every declared name: beyond the first
    SUGGESTION_LIMIT problems of a build none is searched (the search made a file with
    an unknown name on each line quadratic in its length: 245 s for 10,000 lines)."""
    n = SUGGESTION_LIMIT + 50
    text = "m Mirror1\n" + "".join(f"pd P{i} Mirror2.p1.o\n" for i in range(n))
    err = refused(text)
    hints = [d.suggestion for d in err.diagnostics]
    assert len(hints) == n
    assert hints[:SUGGESTION_LIMIT] == ["did you mean 'Mirror1'?"] * SUGGESTION_LIMIT
    assert hints[SUGGESTION_LIMIT:] == [None] * 50


# Statements that share a few names, so that duplicates, forward references, spaces
# taking the same ports, link()s and names declared later meet often.
_NAMES = ["A", "B", "C", "x", "A_p1__B_p1"]
_VALUES = ["0.5", "2", "-1", "x", "y", "A.R", "B.L", "1/0", "C.T*2"]
_TEMPLATES = [
    "laser {n} P={v}",
    "m {n} R={v} T={v}",
    "bs {n} R={v} T=0.5",
    "lens {n} f={v}",
    "s {n} {m}.p1 {k}.p2 L={v}",
    "s {n} {m}.p2 {k}.p1",
    "var {n} {v}",
    "pd {n} {m}.p1.o",
    "ad {n}",
    "gauss {n} {m}.p1.o w0={v} z=0",
    "cav {n} {m}.p2.o",
    "link({m}, {k})",
    "link({m}, 1, {k})",
    "lambda({v})",
    "xaxis({m}.R, lin, 0, 1, 3)",
    "foo {n} 1",
    "hello({n}, {v})",
    "laser({m})",
]


@st.composite
def _layouts(draw) -> str:
    lines = []
    for _ in range(draw(st.integers(2, 9))):
        template = draw(st.sampled_from(_TEMPLATES))
        names = {k: draw(st.sampled_from(_NAMES)) for k in "nmk"}
        lines.append(template.format(v=draw(st.sampled_from(_VALUES)), **names))
    return "\n".join(lines) + "\n"


@settings(
    max_examples=int(os.environ.get("MODESIM_STANDALONE_CASES", "300")),
    derandomize=True,
    database=None,
    deadline=None,
)
@given(_layouts())
def test_no_statement_that_stands_alone_gets_a_problem_the_whole_file_has_not(text):
    """Cut after every line, the first part's standalone problems (the rest is text
    not yet parsed) are problems of the whole file, at the same place in the same
    words."""
    try:
        script = parse_script(text)
    except ModesimError:
        return
    try:
        build_model(script)
        whole = set()
    except ModesimError as exc:
        whole = {(d.message, d.pos) for d in exc.diagnostics}
    for lines in range(1, text.count("\n") + 1):
        block = leading_block(text, lines)
        head = parse_script(block[0]) if block is not None else script
        rest = text[len(block[0]) :] if block is not None else ""
        for d in standalone_problems(head, rest):
            assert (d.message, d.pos) in whole, f"cut after line {lines}: {d.format(text)}"
