"""Layout text -> :class:`~modesim.language.syntax.Script`.

The grammar lives in ``grammars/modesim.lark`` at the top of the repository and
ships as the package data ``modesim.grammars`` (pyproject.toml maps the folder
into the package), loaded with :mod:`importlib.resources`, so that editable,
``pip install .`` and wheel installs all find it. lark builds the LALR(1) parser
from it (``Lark(parser="lalr")``); the lexer is a lark ``Lexer`` subclass passed
to lark as ``lexer=`` (lark's public hook for a custom lexer) and built from the
grammar's own terminal definitions (one compiled regular expression); it gives
whitespace and newlines their KatScript meaning (see the grammar header). The
rule callbacks (a lark ``Transformer`` applied while parsing) build the
immutable syntax tree directly, each node with its
:class:`~modesim.errors.SourcePos` taken from its first and last token. A token
the grammar does not allow (lark's ``UnexpectedToken``), a bad character or an
unbalanced bracket becomes a :class:`~modesim.errors.ModesimError` with
``file:line:col``, what was expected in plain words and a suggestion; when the
file has syntax errors every statement is re-parsed on its own so that all of
them are reported in one go.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterator
from contextvars import ContextVar
from dataclasses import replace
from importlib.resources import files
from operator import itemgetter
from typing import Any, cast

from lark import Lark, Token, Transformer
from lark.exceptions import UnexpectedToken
from lark.lexer import Lexer

from modesim.errors import Diagnostic, ModesimError, SourcePos
from modesim.language._gc import gc_paused
from modesim.language.checks import (
    _BIG_NUMBER_HINT,
    MAX_ERRORS,
    MAX_EXPR_DEPTH,
    SI_EXPONENTS,
    not_a_layout,
    not_a_layout_error,
    nul_error,
    number_value,
    statement_chunks,
    too_deep,
)
from modesim.language.syntax import (
    Arg,
    Array,
    Binary,
    Call,
    CommandStmt,
    ElementStmt,
    Name,
    Number,
    Script,
    String,
    Unary,
)

#: The package (``grammars/`` of the repository, shipped as ``modesim.grammars``)
#: and file name of the grammar.
GRAMMAR_PACKAGE = "modesim.grammars"
GRAMMAR_FILE = "modesim.lark"


def grammar_text() -> str:
    """The text of the layout grammar, read from the installed package data."""
    return files(GRAMMAR_PACKAGE).joinpath(GRAMMAR_FILE).read_text(encoding="utf-8")


_OPEN = {"(": ")", "[": "]"}
_VALUE_TOKENS = ("NAME", "NUMBER", "STRING")


# -------------------------------------------------------------------------- lexer
class _Tok(Token):
    """A lark token that also knows its file (for :class:`SourcePos`).

    The lexer makes one per token, so it sets the fields itself (see
    :func:`_make_tok`) rather than through lark's keyword-checking constructor;
    every field of lark's token is set."""

    __slots__ = ("file",)
    file: str
    # Always set here (lark's token allows None).
    line: int
    column: int
    end_line: int
    end_column: int


_str_new = str.__new__


def _make_tok(kind: str, value: str, line: int, col: int, start: int | None, file: str) -> _Tok:
    """A one-line token of ``value`` at ``line``:``col`` (``start``: its offset in
    the text, None for a token that is not in it)."""
    tok = _str_new(_Tok, value)
    tok.type = kind
    tok.value = value
    tok.line = tok.end_line = line
    tok.column = col
    tok.end_column = col + max(1, len(value))
    tok.start_pos = start
    tok.end_pos = None if start is None else start + len(value)
    tok.file = file
    return tok


class _LexError(Exception):
    """A lexical problem (bad character, unbalanced bracket) at ``pos``."""

    def __init__(self, message: str, pos: SourcePos, hint: str | None):
        super().__init__(message)
        self.diagnostic = Diagnostic(message, pos, hint)


class _LexerTables:
    """What the lexer needs from the grammar: one regular expression with a named
    group per token kind (the group name is the terminal name), and the kinds of
    the brackets and of '='."""

    def __init__(self, terminals: list) -> None:
        pats = {t.name: t.pattern for t in terminals}
        literals = {p.value: name for name, p in pats.items() if p.type == "str"}
        # The kinds start with different characters, so their order only matters
        # for speed (the most frequent first), except among the literals: there the
        # longest comes first, so that '**' wins over '*' and '//' over '/'.
        groups = [(name, pats[name].to_regexp()) for name in ("NAME", "_WS", "NUMBER")]
        groups += [(literals[v], re.escape(v)) for v in sorted(literals, key=len, reverse=True)]
        groups += [(name, pats[name].to_regexp()) for name in ("_NL", "COMMENT", "STRING")]
        self.master = re.compile("|".join(f"(?P<{n}>{rx})" for n, rx in groups))
        #: opening bracket kind -> the text of its closing bracket
        self.closing_of = {literals[o]: c for o, c in _OPEN.items()}
        #: closing bracket kind -> the text of its opening bracket
        self.opening_of = {literals[c]: o for o, c in _OPEN.items()}
        #: the kind of '='
        self.equals = literals["="]


@functools.lru_cache(maxsize=1)
def _lexer_tables() -> _LexerTables:
    return _LexerTables(list(_lark().terminals))


def _bad_character(source: str, i: int, line: int, line_start: int, filename: str) -> _LexError:
    col = i - line_start + 1
    char = source[i]
    hint = "names start with a letter or '_', numbers with a digit or '.'"
    if char in "\"'":
        hint = "close the string on the same line"
    elif char == ";":
        hint = "statements end at the end of the line; put each on its own line"
    return _LexError(
        f"unexpected character '{char}'", SourcePos(filename, line, col, line, col + 1), hint
    )


def tokenize(source: str, filename: str = "<string>", first_line: int = 1) -> Iterator[_Tok]:
    """Lark tokens of ``source`` with KatScript whitespace rules applied.

    At bracket depth 0 a run of spaces is one ``_WS`` separator, except at the
    start or end of a line and next to ``=`` (``R = 0.9`` is accepted); blank and
    comment-only lines collapse into one ``_NL``; a final ``_NL`` is added.
    Inside ``(...)``/``[...]`` spaces, newlines and comments are dropped, so
    commands and arrays may span lines. Bad characters and unbalanced brackets
    raise ``_LexError`` pointing at the culprit. ``first_line`` is the line number
    of the first line of ``source`` (for re-parsing one statement of a file).
    """
    tables = _lexer_tables()
    closing_of, opening_of, equals = tables.closing_of, tables.opening_of, tables.equals
    new = _str_new
    line = first_line
    line_start = 0
    pos = 0  # where the next token must start (a gap is a bad character)
    stack: list[_Tok] = []  # open brackets
    prev: str | None = None  # kind of the last token yielded
    ws_start = -1  # offset of a pending top-level run of spaces, -1 if none
    last: _Tok | None = None
    # (The token fields are set inline, as in _make_tok: this loop runs once per
    # token of every layout.)
    for m in tables.master.finditer(source):
        i, j = m.span()
        if i != pos:
            raise _bad_character(source, pos, line, line_start, filename)
        pos = j
        kind = m.lastgroup
        if kind == "_WS":
            if not stack:
                ws_start = i
            continue
        if kind == "_NL":
            value = source[i:j]
            if not stack:
                ws_start = -1
                if prev is not None and prev != "_NL":
                    last = _make_tok("_NL", "\n", line, i - line_start + 1, i, filename)
                    yield last
                    prev = "_NL"
            line += value.count("\n")
            line_start = i + value.rfind("\n") + 1
            continue
        if kind == "COMMENT":
            continue
        assert kind is not None
        value = source[i:j]
        col = i - line_start + 1
        if ws_start >= 0:
            if prev is not None and prev != "_NL" and prev != equals and kind != equals:
                ws = source[ws_start:i]
                yield _make_tok("_WS", ws, line, ws_start - line_start + 1, ws_start, filename)
            ws_start = -1
        tok = new(_Tok, value)
        tok.type = kind
        tok.value = value
        tok.line = tok.end_line = line
        tok.column = col
        tok.end_column = col + j - i
        tok.start_pos = i
        tok.end_pos = j
        tok.file = filename
        if kind in closing_of:
            stack.append(tok)
        elif kind in opening_of:
            if not stack:
                raise _LexError(
                    f"unmatched '{value}'",
                    _tok_pos(tok),
                    "remove it, or add the opening bracket it closes",
                )
            open_tok = stack.pop()
            if opening_of[kind] != open_tok.value:
                raise _LexError(
                    f"'{value}' does not close the '{open_tok.value}' opened at line "
                    f"{open_tok.line}, column {open_tok.column}",
                    _tok_pos(tok),
                    f"close it with '{closing_of[open_tok.type]}'",
                )
        yield tok
        last = tok
        prev = kind
    n = len(source)
    if pos != n:
        raise _bad_character(source, pos, line, line_start, filename)
    if stack:
        open_tok = stack[-1]
        raise _LexError(
            f"'{open_tok.value}' is never closed",
            _tok_pos(open_tok),
            f"add the matching '{closing_of[open_tok.type]}'",
        )
    if last is not None and prev != "_NL":
        yield _make_tok("_NL", "\n", line, n - line_start + 1, None, filename)


# Positions and the most frequent syntax nodes are built by filling the instance
# dict of an uninitialised object (``_object_new(cls).__dict__``) rather than by
# the frozen dataclass constructors, whose per-field ``object.__setattr__`` made
# them about twice as slow: the parser builds one position and one node per value
# token. (They are plain frozen dataclasses without __slots__;
# tests/language/test_parser_api.py checks that the results equal the
# constructors'.)
_object_new = object.__new__


def _tok_pos(tok: _Tok) -> SourcePos:
    """The position of ``tok``."""
    p = _object_new(SourcePos)
    d = p.__dict__
    d["file"] = tok.file
    d["line"] = tok.line
    d["column"] = tok.column
    d["end_line"] = tok.end_line
    d["end_column"] = tok.end_column
    return p


def _span(first: Any, last: Any) -> SourcePos:
    """The span from the start of ``first`` to the end of ``last`` (tokens or
    syntax nodes)."""
    a = first if isinstance(first, _Tok) else first.pos
    b = last if isinstance(last, _Tok) else last.pos
    p = _object_new(SourcePos)
    d = p.__dict__
    d["file"] = a.file
    d["line"] = a.line
    d["column"] = a.column
    d["end_line"] = b.end_line
    d["end_column"] = b.end_column
    return p


# -------------------------------------------------------------------- transformer
#: number_value for the parser: layouts repeat their literals (0, 1, 1m, ...).
_number_value = functools.lru_cache(maxsize=4096)(number_value)


def _unescape(raw: str) -> str:
    body = raw[1:-1]
    if "\\" not in body:
        return body
    out, i = [], 0
    simple = {"n": "\n", "t": "\t", "\\": "\\", "'": "'", '"': '"'}
    while i < len(body):
        c = body[i]
        if c == "\\" and i + 1 < len(body):
            out.append(simple.get(body[i + 1], "\\" + body[i + 1]))
            i += 2
        else:
            out.append(c)
            i += 1
    return "".join(out)


class _ToSyntax(Transformer):
    """Rule callbacks of the LALR parser: children -> immutable syntax nodes.

    The parser keeps every token in the children (``keep_all_tokens``: no
    filtering pass per rule), so the callbacks skip separators themselves.
    Stateless (positions come from the tokens, which carry their file), so one
    instance serves every parse."""

    # statements
    def start(self, children: list) -> tuple:
        # _NL? statements?
        if children and isinstance(children[-1], list):
            return tuple(children[-1])
        return ()

    def statements(self, children: list) -> list:
        # statement _NL | statements statement _NL; the list is private to this
        # parse, so appending in place is safe.
        if len(children) == 2:
            return [children[0]]
        children[0].append(children[1])
        return children[0]

    def _list(self, children: list) -> list:
        # Left-recursive list rules: item | list SEPARATOR item.
        if len(children) == 1:
            return [children[0]]
        children[0].append(children[2])
        return children[0]

    element_args = call_args = exprs = values = _list

    def element(self, children: list) -> ElementStmt:
        # KIND _WS NAME (_WS element_args)?
        kind, name = children[0], children[2]
        args = children[4] if len(children) > 3 else ()
        return ElementStmt(
            kind=kind.value,
            name=name.value.lstrip("&"),
            args=tuple(args),
            pos=_span(kind, args[-1] if args else name),
            kind_pos=_tok_pos(kind),
            name_pos=_tok_pos(name),
        )

    def command(self, children: list) -> CommandStmt:
        # NAME LPAR (call_args ","?)? RPAR
        name, rpar = children[0], children[-1]
        return CommandStmt(
            name=name.value,
            args=tuple(children[2]) if len(children) > 3 else (),
            pos=_span(name, rpar),
            name_pos=_tok_pos(name),
        )

    # (The frequent nodes are built fast, see _object_new; tok.value is the
    # token's text as a plain str, cheaper than str(tok).)
    def positional(self, children: list) -> Arg:
        (value,) = children
        arg = _object_new(Arg)
        d = arg.__dict__
        d["key"] = None
        d["value"] = value
        d["pos"] = value.pos
        d["key_pos"] = None
        return arg

    def keyword(self, children: list) -> Arg:
        key, _eq, value = children
        arg = _object_new(Arg)
        d = arg.__dict__
        d["key"] = key.value
        d["value"] = value
        d["pos"] = _span(key, value)
        d["key_pos"] = _tok_pos(key)
        return arg

    # expressions
    def number(self, children: list) -> Number:
        (tok,) = children
        node = _object_new(Number)
        d = node.__dict__
        d["pos"] = _tok_pos(tok)
        try:
            d["value"] = _number_value(tok.value)
        except ValueError as exc:
            raise _LexError(str(exc), d["pos"], _BIG_NUMBER_HINT) from None
        d["text"] = tok.value
        return node

    def name(self, children: list) -> Name:
        (tok,) = children
        node = _object_new(Name)
        d = node.__dict__
        d["pos"] = _tok_pos(tok)
        d["name"] = tok.value.lstrip("&")
        return node

    def string(self, children: list) -> String:
        (tok,) = children
        return String(_tok_pos(tok), _unescape(tok.value))

    def array(self, children: list) -> Array:
        # LSQB (values ","?)? RSQB
        lsqb, rsqb = children[0], children[-1]
        return Array(_span(lsqb, rsqb), tuple(children[1]) if len(children) > 2 else ())

    def call(self, children: list) -> Call:
        # NAME LPAR exprs? RPAR
        func, rpar = children[0], children[-1]
        args = tuple(children[2]) if len(children) > 3 else ()
        return Call(_span(func, rpar), func.value, args, _tok_pos(func))

    def paren(self, children: list) -> Any:
        lpar, expr, rpar = children
        # The parenthesised expression spans its parentheses (for error carets).
        return replace(expr, pos=_span(lpar, rpar))

    # The one-child alternatives of the precedence levels (an atom, product or
    # unary that is an expr, term or factor; an array that is an atom) pass their
    # child through; itemgetter is a C callable, so these most frequent reductions
    # cost no Python call.
    expr = term = factor = atom = staticmethod(itemgetter(0))

    @staticmethod
    def _binary(op: str) -> Any:
        def rule(self: _ToSyntax, children: list) -> Binary:
            left, _op, right = children
            node = _object_new(Binary)
            d = node.__dict__
            d["pos"] = _span(left, right)
            d["op"] = op
            d["left"] = left
            d["right"] = right
            return node

        return rule

    add = _binary("+")
    sub = _binary("-")
    mul = _binary("*")
    div = _binary("/")
    floordiv = _binary("//")
    pow = _binary("**")

    def neg(self, children: list) -> Unary:
        sign, operand = children
        return Unary(_span(sign, operand), "-", operand)

    def pos(self, children: list) -> Unary:
        sign, operand = children
        return Unary(_span(sign, operand), "+", operand)


# -------------------------------------------------------------------------- parser
#: The file name and first line number of the text being parsed, for the lexer
#: (lark hands a custom lexer only the text).
_ORIGIN: ContextVar[tuple[str, int]] = ContextVar("modesim_layout_origin")


class _KatScriptLexer(Lexer):
    """The lexer lark runs (``Lark(lexer=_KatScriptLexer)``): :func:`tokenize`
    for the file and first line that :func:`_parse_statements` set in
    ``_ORIGIN``.

    It uses lark's plain custom-lexer interface (``lex(text)``), the same from
    lark 1.1 to 1.3. The terminals are read from the grammar by
    :func:`_lexer_tables`, so the configuration lark passes is not needed."""

    def __init__(self, lexer_conf: object) -> None:
        pass

    def lex(self, data: str) -> Iterator[Token]:  # type: ignore[override]
        filename, first_line = _ORIGIN.get()
        # The whole text is lexed first (that is about 10 % faster than handing
        # lark the generator, whose frames would alternate with lark's). A lexical
        # error is raised after the tokens before it, where a lazy lexer raises
        # it, so that a syntax error earlier in the text is still reported first.
        tokens: list[Token] = []
        try:
            tokens.extend(tokenize(data, filename, first_line))
        except _LexError as exc:
            return _tokens_then_raise(tokens, exc)
        return iter(tokens)


def _tokens_then_raise(tokens: list[Token], exc: _LexError) -> Iterator[Token]:
    yield from tokens
    raise exc


@functools.lru_cache(maxsize=1)
def _lark() -> Lark:
    """The LALR parser with the custom lexer and the syntax-tree callbacks, built
    once per process."""
    return Lark(
        grammar_text(),
        parser="lalr",
        lexer=_KatScriptLexer,
        transformer=_ToSyntax(),
        keep_all_tokens=True,
    )


@functools.lru_cache(maxsize=1)
def _terminal_words() -> dict[str, str]:
    """Terminal name -> how to say it in an error message."""
    words = {
        "NAME": "a name",
        "NUMBER": "a number",
        "STRING": "a string",
        "_NL": "the end of the line",
        "_WS": "a space",
        "$END": "the end of the file",
    }
    for term in _lark().terminals:
        if term.name not in words and term.pattern.type == "str":
            words[term.name] = f"'{term.pattern.value}'"
    return words


_OPERATORS = {"+", "-", "*", "/", "//", "**"}


def _expected_words(expected: set[str]) -> str:
    words = _terminal_words()
    items = sorted(words.get(e, e) for e in expected)
    ops = [w for w in items if w.strip("'") in _OPERATORS]
    rest = [w for w in items if w not in ops]
    if len(ops) >= 3:
        rest.append("an operator (+ - * / // **)")
    else:
        rest.extend(ops)
    if not rest:
        return "something else"
    if len(rest) == 1:
        return rest[0]
    return ", ".join(rest[:-1]) + " or " + rest[-1]


def _describe_token(tok: Token) -> str:
    if tok.type == "_WS":
        return "space"
    if tok.type == "_NL":
        return "end of line"
    if tok.type == "$END":
        return "end of file"
    if tok.type == "NAME":
        return f"name '{tok}'"
    if tok.type == "NUMBER":
        return f"number '{tok}'"
    if tok.type == "STRING":
        return f"string {tok}"
    return f"'{tok}'"


def _line_text(text: str, line: int, first_line: int = 1) -> str:
    """Line ``line`` of the file, looked up in ``text`` (the part of the file that
    starts at line ``first_line``: one statement when re-parsing, so that the
    diagnostics of a file stay linear in its size)."""
    lines = text.splitlines()
    i = line - first_line
    return lines[i] if 0 <= i < len(lines) else ""


def _syntax_diagnostic(
    exc: _SyntaxError, text: str, filename: str, first_line: int = 1
) -> Diagnostic:
    """A plain-words diagnostic for a token the grammar does not allow here
    (``text``: what was parsed, starting at line ``first_line`` of the file)."""
    tok = exc.token
    if tok.type == "$END":
        line = max(1, first_line + text.count("\n"))
        pos = SourcePos(filename, line, len(_line_text(text, line, first_line)) + 1)
    else:
        assert isinstance(tok, _Tok)  # only lark's end-of-input token is not ours
        pos = _tok_pos(tok)
    expected = set(exc.expected) - {"$END"}
    text = _line_text(text, pos.line, first_line)
    before = text[: pos.column - 1]
    words = before.split()
    msg = f"unexpected {_describe_token(tok)}; expected {_expected_words(expected)}"
    hint = None

    if tok.type == "_NL" and before.rstrip().endswith("="):
        msg = "missing value after '='"
        hint = "write key=value without spaces around the value, e.g. R=0.99"
    elif tok.type == "_NL" and len(words) == 1 and "(" not in before:
        msg, hint = _lone_word(words[0])
        col = before.index(words[0]) + 1
        pos = SourcePos(filename, pos.line, col, pos.line, col + len(words[0]))
    elif tok.type == "_WS":
        msg = "unexpected space inside an expression"
        hint = (
            "arguments of an element statement are separated by spaces, so an "
            "expression there cannot contain spaces: write it without them (1-T) or in "
            "parentheses ((1 - T))"
        )
    elif tok == "(" and len(words) == 1 and before.endswith((" ", "\t")):
        msg = f"space between '{words[0]}' and '('"
        hint = f"write '{words[0]}(...)' with no space before '('"
    elif tok.type in ("NAME", "NUMBER") and before[-1:].isalnum():
        msg = f"unexpected {_describe_token(tok)} directly after '{words[-1] if words else ''}'"
        hint = (
            "separate arguments with a space; a number takes at most one SI suffix "
            "(p n u m k M G T) and no unit"
        )
    elif tok.type in _VALUE_TOKENS and "COMMA" in expected:
        hint = "separate the arguments of a command with ','"
    return Diagnostic(msg, pos, hint)


def _lone_word(word: str) -> tuple[str, str | None]:
    """Message and hint for a line holding a single word."""
    from modesim.errors import did_you_mean
    from modesim.registry import COMMAND_TABLE, ELEMENTS

    if word in COMMAND_TABLE:
        return f"'{word}' is a command and needs parentheses", f"write '{word}(...)'"
    if word in ELEMENTS:
        spec = ELEMENTS[word]
        example = f"{word} {spec.aliases[0] if spec.aliases else word[:1]}1"
        return (
            f"'{word}' needs a name",
            f"an element is written 'KIND NAME args...', e.g. '{example}'",
        )
    hint = did_you_mean(word, [*ELEMENTS, *COMMAND_TABLE])
    return f"'{word}' is not an element or a command", hint


class _SyntaxError(Exception):
    """The parser met ``token`` where it expected one of ``expected`` (terminal
    names)."""

    def __init__(self, token: Token, expected: set[str]):
        super().__init__(str(token))
        self.token = token
        self.expected = expected


def _run_parser(text: str, filename: str, first_line: int) -> tuple:
    """The statements of ``text`` (lark's LALR parser over :func:`tokenize`);
    ``_LexError`` or ``_SyntaxError`` on bad input."""
    origin = _ORIGIN.set((filename, first_line))
    try:
        return cast(tuple, _lark().parse(text))
    except UnexpectedToken as exc:
        raise _SyntaxError(exc.token, set(exc.expected)) from None
    finally:
        _ORIGIN.reset(origin)


def _parse_statements(
    text: str, filename: str, first_line: int = 1, source: str | None = None
) -> tuple:
    """Parse ``text`` (starting at line ``first_line`` of the file ``source``) to
    a tuple of statements, raising ModesimError (one diagnostic) on bad syntax."""
    source = text if source is None else source
    try:
        return _run_parser(text, filename, first_line)
    except _LexError as exc:
        raise ModesimError(exc.diagnostic, source) from None
    except _SyntaxError as exc:
        opener = _unclosed_before(text, filename, first_line, exc.token)
        if opener is not None:
            diag = Diagnostic(
                f"'{opener!s}' is not closed before line {exc.token.line}",
                _tok_pos(opener),
                f"add the matching '{_OPEN[str(opener)]}' (newlines inside brackets do not "
                "end a statement)",
            )
        else:
            diag = _syntax_diagnostic(exc, text, filename, first_line)
        raise ModesimError(diag, source) from None


def _unclosed_before(text: str, filename: str, first_line: int, bad: Token) -> _Tok | None:
    """The innermost bracket still open at token ``bad`` if it was opened on an
    earlier line (then a forgotten closing bracket is the likely mistake)."""
    if not isinstance(bad, _Tok):  # lark's end-of-input token
        return None
    stack: list[_Tok] = []
    try:
        for tok in tokenize(text, filename, first_line):
            if (tok.line, tok.column) >= (bad.line, bad.column):
                break
            if tok.type in ("LPAR", "LSQB"):
                stack.append(tok)
            elif tok.type in ("RPAR", "RSQB") and stack:
                stack.pop()
    except _LexError:
        return None
    if stack and stack[-1].line < bad.line:
        return stack[-1]
    return None


def parse_script(source: str, filename: str = "<string>") -> Script:
    """Parse layout text into a :class:`Script` syntax tree.

    A leading UTF-8 byte order mark is ignored. Raises :class:`ModesimError` with one
    diagnostic per statement that has a syntax error (``file:line:col``, expected
    tokens in plain words, a hint), for a NUL character (a binary file), and for an
    expression nested deeper than :data:`MAX_EXPR_DEPTH`.
    """
    if source.startswith("\ufeff"):
        source = source[1:]
    nul = source.find("\x00")
    if nul >= 0:
        raise nul_error(source, nul, filename)
    try:
        with gc_paused():
            statements = _parse_statements(source, filename)
    except ModesimError as first:
        raise _all_syntax_errors(source, filename, first) from None
    deep = [d for st in statements for a in st.args if (d := too_deep(a.value)) is not None]
    if deep:
        raise ModesimError(deep, source)
    return Script(statements=statements, filename=filename, source=source)


def parse_rest(head: Script, source: str) -> Script:
    """The syntax tree of ``source`` (without a byte order mark) from the tree ``head``
    of its first whole statements (``head.source``, a prefix of ``source`` as
    :func:`~modesim.language.checks.leading_block` cuts it): only the rest is parsed;
    the result, errors included, is :func:`parse_script`'s of the whole ``source``."""
    rest = source[len(head.source) :]
    tail = None
    if "\x00" not in rest:  # a NUL, even in a comment, is parse_script's to report
        try:
            with gc_paused():
                tail = _parse_statements(rest, head.filename, head.source.count("\n") + 1, source)
        except ModesimError:
            pass  # every syntax error of the file, reported as parse_script does
    if tail is None or any(too_deep(a.value) is not None for st in tail for a in st.args):
        return parse_script(source, head.filename)
    return Script(statements=head.statements + tail, filename=head.filename, source=source)


def _all_syntax_errors(source: str, filename: str, first: ModesimError) -> ModesimError:
    """Re-parse statement by statement to report every syntax error, not just the
    first (falls back to the first when the split cannot isolate it), up to
    :data:`MAX_ERRORS`; then a last diagnostic says how many lines were not
    checked."""
    diags: list[Diagnostic] = []
    n_statements = 0
    for start_line, chunk in statement_chunks(source):
        if len(diags) >= MAX_ERRORS:
            rest = source.count("\n") + 1 - start_line + (not source.endswith("\n"))
            diags.append(
                Diagnostic(
                    f"stopped after {len(diags)} syntax errors; the {rest} line(s) from line "
                    f"{start_line} on were not checked",
                    None,
                    "fix these first (are the lines of this file layout statements?)",
                )
            )
            break
        if not chunk.strip() or chunk.lstrip().startswith("#"):
            continue
        n_statements += 1
        try:
            _parse_statements(chunk, filename, start_line, source)
        except ModesimError as exc:
            diags.extend(exc.diagnostics)
    if not diags:
        diags = list(first.diagnostics)
    elif len(diags) >= n_statements and not_a_layout(filename):
        return not_a_layout_error(filename, diags[0], n_statements)
    return ModesimError(diags, source)


__all__ = [
    "GRAMMAR_FILE",
    "GRAMMAR_PACKAGE",
    "MAX_EXPR_DEPTH",
    "SI_EXPONENTS",
    "Script",
    "number_value",
    "parse_rest",
    "parse_script",
]
