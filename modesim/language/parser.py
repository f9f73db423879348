"""Layout text -> :class:`~modesim.language.syntax.Script`.

The grammar lives in ``grammars/modesim.lark`` at the top of the repository and
ships as the package data ``modesim.grammars`` (pyproject.toml maps the folder
into the package), read with :mod:`importlib.resources`, so that editable,
``pip install .`` and wheel installs all find it (LALR(1)). The lexer here
is built from the grammar's own terminal definitions (one compiled regular
expression) and gives whitespace and newlines their KatScript meaning (see the
grammar header). Its tokens drive the LALR(1) automaton of the lark grammar
(lark's tables and rule callbacks, run by a lean shift/reduce loop here; lark's
own interactive parser is the fallback), and the callbacks build the immutable
syntax tree directly, each node with its :class:`~modesim.errors.SourcePos`
taken from its first and last token. A token the grammar does not allow
(lark's UnexpectedToken), a bad character or an unbalanced bracket becomes a
:class:`~modesim.errors.ModesimError` with ``file:line:col``, what was expected
in plain words and a suggestion; when the file has syntax errors every
statement is re-parsed on its own so that all of them are reported in one go.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterator
from dataclasses import replace
from importlib.resources import files

from lark import Lark, Transformer
from lark.exceptions import UnexpectedToken

from modesim.errors import Diagnostic, ModesimError, SourcePos
from modesim.language._gc import gc_paused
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


#: SI suffixes of KatScript numbers, as decimal exponents (exact decimal scaling).
SI_EXPONENTS = {"p": -12, "n": -9, "u": -6, "m": -3, "k": 3, "M": 6, "G": 9, "T": 12}

_OPEN = {"(": ")", "[": "]"}
_CLOSE = {")": "(", "]": "["}
_VALUE_TOKENS = ("NAME", "NUMBER", "STRING")


# -------------------------------------------------------------------------- lexer
class _Tok(str):
    """A token: its text (as the str value) plus kind, position and file.

    A light str subclass (like lark's Token, which it replaces for speed): the
    parser callbacks only need ``str(tok)`` and the position fields."""

    __slots__ = ("column", "end_column", "end_line", "file", "line", "type")


def _make_tok(kind, value, line, col, end_col, file) -> _Tok:
    tok = str.__new__(_Tok, value)
    tok.type = kind
    tok.line = tok.end_line = line
    tok.column = col
    tok.end_column = end_col
    tok.file = file
    return tok


class _LexError(Exception):
    """A lexical problem (bad character, unbalanced bracket) at ``pos``."""

    def __init__(self, message: str, pos: SourcePos, hint: str | None):
        super().__init__(message)
        self.diagnostic = Diagnostic(message, pos, hint)


@functools.lru_cache(maxsize=1)
def _lexer_tables() -> tuple[re.Pattern, dict[str, str]]:
    """The master regular expression (from the grammar's terminals) and the map
    literal -> terminal name."""
    lark = _lark()
    pats = {t.name: t.pattern for t in lark.terminals}
    literals = {p.value: name for name, p in pats.items() if p.type == "str"}
    groups = [
        ("COMMENT", pats["COMMENT"].to_regexp()),
        ("_NL", pats["_NL"].to_regexp()),
        ("_WS", pats["_WS"].to_regexp()),
        ("NUMBER", pats["NUMBER"].to_regexp()),
        ("NAME", pats["NAME"].to_regexp()),
        ("STRING", pats["STRING"].to_regexp()),
        # Longest literal first, so that '**' wins over '*' and '//' over '/'.
        ("LIT", "|".join(re.escape(v) for v in sorted(literals, key=len, reverse=True))),
    ]
    master = re.compile("|".join(f"(?P<{n}>{rx})" for n, rx in groups))
    return master, literals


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
    master, literals = _lexer_tables()
    match = master.match
    n = len(source)
    i = 0
    line = first_line
    line_start = 0
    stack: list[_Tok] = []
    prev: str | None = None  # kind of the last emitted token ('=' for an equals sign)
    pending_ws: _Tok | None = None
    last: _Tok | None = None
    while i < n:
        m = match(source, i)
        if m is None:
            col = i - line_start + 1
            char = source[i]
            hint = "names start with a letter or '_', numbers with a digit or '.'"
            if char in "\"'":
                hint = "close the string on the same line"
            elif char == ";":
                hint = "statements end at the end of the line; put each on its own line"
            pos = SourcePos(filename, line, col, line, col + 1)
            raise _LexError(f"unexpected character '{char}'", pos, hint)
        kind = m.lastgroup
        value = m.group()
        j = m.end()
        col = i - line_start + 1
        if kind == "_NL":
            if not stack:
                pending_ws = None
                if prev is not None and prev != "_NL":
                    last = _make_tok("_NL", "\n", line, col, col + 1, filename)
                    yield last
                    prev = "_NL"
            line += value.count("\n")
            line_start = i + value.rfind("\n") + 1
            i = j
            continue
        if kind == "COMMENT":
            i = j
            continue
        if kind == "_WS":
            if not stack:
                pending_ws = _make_tok("_WS", value, line, col, col + len(value), filename)
            i = j
            continue
        if kind == "LIT":
            kind = literals[value]
        tok = _make_tok(kind, value, line, col, col + len(value), filename)
        if pending_ws is not None:
            if prev not in (None, "_NL", "=") and value != "=":
                yield pending_ws
            pending_ws = None
        if value in _OPEN and kind != "STRING":
            stack.append(tok)
        elif value in _CLOSE and kind != "STRING":
            if not stack:
                raise _LexError(
                    f"unmatched '{value}'",
                    _tok_pos(tok),
                    "remove it, or add the opening bracket it closes",
                )
            opener = stack.pop()
            if _OPEN[str(opener)] != value:
                raise _LexError(
                    f"'{value}' does not close the '{opener!s}' opened at line "
                    f"{opener.line}, column {opener.column}",
                    _tok_pos(tok),
                    f"close it with '{_OPEN[str(opener)]}'",
                )
        yield tok
        last = tok
        prev = "=" if value == "=" else kind
        i = j
    if stack:
        opener = stack[-1]
        raise _LexError(
            f"'{opener!s}' is never closed",
            _tok_pos(opener),
            f"add the matching '{_OPEN[str(opener)]}'",
        )
    if last is not None and prev != "_NL":
        yield _make_tok("_NL", "\n", line, n - line_start + 1, n - line_start + 2, filename)


def _fast_pos_factory():
    """SourcePos(file, line, column, end_line, end_column), built without the
    frozen dataclass's per-field ``object.__setattr__`` (about 3x faster; the
    parser makes one per token). Falls back to the constructor if SourcePos ever
    gets __slots__."""
    if "__slots__" in SourcePos.__dict__:  # pragma: no cover - not the case today
        return SourcePos
    new = object.__new__

    def make(file, line, column, end_line, end_column):
        p = new(SourcePos)
        p.__dict__.update(
            file=file, line=line, column=column, end_line=end_line, end_column=end_column
        )
        return p

    return make


_new_pos = _fast_pos_factory()


def _tok_pos(tok: _Tok) -> SourcePos:
    return _new_pos(tok.file, tok.line, tok.column, tok.end_line, tok.end_column)


def _span(first, last) -> SourcePos:
    """The span from the start of ``first`` to the end of ``last`` (tokens or
    syntax nodes)."""
    if isinstance(first, _Tok):
        file, line, col = first.file, first.line, first.column
    else:
        a = first.pos
        file, line, col = a.file, a.line, a.column
    if isinstance(last, _Tok):
        return _new_pos(file, line, col, last.end_line, last.end_column)
    b = last.pos
    return _new_pos(file, line, col, b.end_line, b.end_column)


# -------------------------------------------------------------------- transformer
def number_value(text: str) -> int | float | complex:
    """The value of a KatScript number literal (``'1.5m'`` -> 0.0015, ``'2j'`` -> 2j).

    The SI suffix scales by an exact decimal exponent, so ``1.5m`` equals the
    float ``1.5e-3`` bit for bit.
    """
    s = text.replace("_", "")
    if s[-1] in "jJ":
        return complex(0.0, float(s[:-1]))
    if s[-1] in SI_EXPONENTS:
        return float(f"{s[:-1]}e{SI_EXPONENTS[s[-1]]}")
    if any(c in s for c in ".eE"):
        return float(s)
    return int(s)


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

    Stateless (positions come from the tokens, which carry their file), so one
    instance serves every parse."""

    # statements
    def start(self, children):
        return tuple(children[0]) if children else ()

    def _list(self, children):
        # Left-recursive list rules: (item) or (list, item); the list is private to
        # this parse, so appending in place is safe.
        if len(children) == 1:
            return [children[0]]
        children[0].append(children[-1])
        return children[0]

    statements = element_args = call_args = exprs = values = _list

    def element(self, children):
        kind, name, *rest = children
        args = rest[0] if rest else ()
        return ElementStmt(
            kind=str(kind),
            name=str(name).lstrip("&"),
            args=tuple(args),
            pos=_span(kind, args[-1] if args else name),
            kind_pos=_tok_pos(kind),
            name_pos=_tok_pos(name),
        )

    def command(self, children):
        name, _lpar, *rest, rpar = children
        return CommandStmt(
            name=str(name),
            args=tuple(rest[0]) if rest else (),
            pos=_span(name, rpar),
            name_pos=_tok_pos(name),
        )

    def positional(self, children):
        (value,) = children
        return Arg(key=None, value=value, pos=value.pos)

    def keyword(self, children):
        key, value = children
        return Arg(key=str(key), value=value, pos=_span(key, value), key_pos=_tok_pos(key))

    # expressions
    def number(self, children):
        (tok,) = children
        return Number(_tok_pos(tok), number_value(str(tok)), str(tok))

    def name(self, children):
        (tok,) = children
        return Name(_tok_pos(tok), str(tok).lstrip("&"))

    def string(self, children):
        (tok,) = children
        return String(_tok_pos(tok), _unescape(str(tok)))

    def array(self, children):
        lsqb, *rest, rsqb = children
        return Array(_span(lsqb, rsqb), tuple(rest[0]) if rest else ())

    def call(self, children):
        func, _lpar, *rest, rpar = children
        args = tuple(rest[0]) if rest else ()
        return Call(_span(func, rpar), str(func), args, _tok_pos(func))

    def paren(self, children):
        lpar, expr, rpar = children
        # The parenthesised expression spans its parentheses (for error carets).
        return replace(expr, pos=_span(lpar, rpar))

    def _binary(op):
        def rule(self, children):
            left, right = children
            return Binary(_span(left, right), op, left, right)

        return rule

    add = _binary("+")
    sub = _binary("-")
    mul = _binary("*")
    div = _binary("/")
    floordiv = _binary("//")
    pow = _binary("**")
    del _binary

    def neg(self, children):
        sign, operand = children
        return Unary(_span(sign, operand), "-", operand)

    def pos(self, children):
        sign, operand = children
        return Unary(_span(sign, operand), "+", operand)


# -------------------------------------------------------------------------- parser
@functools.lru_cache(maxsize=1)
def _lark() -> Lark:
    """The LALR parser with the syntax-tree callbacks, built once per process."""
    return Lark(
        grammar_text(),
        parser="lalr",
        lexer="basic",
        transformer=_ToSyntax(),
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


def _describe_token(tok: _Tok) -> str:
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


def _line_text(source: str, line: int) -> str:
    lines = source.splitlines()
    return lines[line - 1] if 1 <= line <= len(lines) else ""


def _syntax_diagnostic(exc: _SyntaxError, source: str, filename: str) -> Diagnostic:
    """A plain-words diagnostic for a token the grammar does not allow here."""
    tok = exc.token
    if tok.type == "$END":
        line = max(1, source.count("\n") + 1)
        pos = SourcePos(filename, line, len(_line_text(source, line)) + 1)
    else:
        pos = _tok_pos(tok)
    expected = set(exc.expected) - {"$END"}
    text = _line_text(source, pos.line)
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
    from modesim.elements.registry import COMMAND_TABLE, ELEMENTS
    from modesim.errors import did_you_mean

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


def _statement_chunks(source: str) -> list[tuple[int, str]]:
    """Split ``source`` into (first line number, text) chunks, one per top-level
    statement line group (a newline inside brackets does not end a chunk)."""
    chunks: list[tuple[int, str]] = []
    depth = 0
    start_line = 1
    buf: list[str] = []
    quote = None
    line = 1
    i = 0
    n = len(source)
    while i < n:
        c = source[i]
        buf.append(c)
        if quote:
            if c == "\\":
                if i + 1 < n:
                    buf.append(source[i + 1])
                i += 2
                continue
            if c == quote or c == "\n":
                quote = None
        elif c in "\"'":
            quote = c
        elif c == "#":
            j = source.find("\n", i)
            j = n if j < 0 else j
            buf.append(source[i + 1 : j])
            i = j
            continue
        elif c in "([":
            depth += 1
        elif c in ")]":
            depth = max(0, depth - 1)
        if c == "\n":
            line += 1
            if depth == 0:
                chunks.append((start_line, "".join(buf)))
                buf = []
                start_line = line
        i += 1
    if buf:
        chunks.append((start_line, "".join(buf)))
    return chunks


class _SyntaxError(Exception):
    """The parser met ``token`` where it expected one of ``expected`` (terminal
    names)."""

    def __init__(self, token: _Tok, expected: set[str]):
        super().__init__(str(token))
        self.token = token
        self.expected = expected


@functools.lru_cache(maxsize=1)
def _tables():
    """lark's LALR tables and rule callbacks for a direct driver, or None when this
    lark version lays them out differently (then the public interactive parser is
    used, about twice as slow)."""
    try:
        from lark.parsers.lalr_analysis import Shift

        inner = _lark().parser.parser.parser
        table = inner.parse_table
        # Plain-str keys (lark's are Token objects with a Python-level __eq__, which
        # dominated the lookups) and, per reduction, (size, callback, goto symbol).
        states = {
            state: {
                str(sym): (action is Shift, arg if action is Shift else _reduction(arg))
                for sym, (action, arg) in row.items()
            }
            for state, row in table.states.items()
        }
        callbacks = inner.callbacks
        states = {
            state: {
                sym: (
                    is_shift,
                    arg if is_shift else (arg[0], callbacks[arg[2]], arg[1], arg[2].expansion),
                )
                for sym, (is_shift, arg) in row.items()
            }
            for state, row in states.items()
        }
        return states, table.start_states["start"], table.end_states["start"]
    except (AttributeError, ImportError, KeyError):  # pragma: no cover - other lark layouts
        return None


def _reduction(rule) -> tuple:
    # A '?rule' alternative with one non-terminal child returns that child
    # unchanged (lark's ExpandSingleChild): mark it so that the driver skips the
    # callback (size 0 below means "pass the top value through").
    passthrough = (
        rule.options.expand1
        and len(rule.expansion) == 1
        and not rule.expansion[0].is_term
        and rule.alias is None
    )
    return (0 if passthrough else len(rule.expansion)), str(rule.origin.name), rule


def _drive(tokens: Iterator[_Tok]) -> tuple:
    """Run the LALR(1) automaton over ``tokens`` (the same shift/reduce loop as
    lark's, without its per-token bookkeeping) and return the start rule's value."""
    tables = _tables()
    if tables is None:  # pragma: no cover - other lark layouts
        return _drive_interactive(tokens)
    states, start, end = tables
    state_stack = [start]
    value_stack: list = []
    last = None
    for tok in tokens:
        last = tok
        kind = tok.type
        while True:
            row = states[state_stack[-1]]
            try:
                is_shift, arg = row[kind]
            except KeyError:
                raise _SyntaxError(tok, {k for k in row if k.isupper()}) from None
            if is_shift:
                state_stack.append(arg)
                value_stack.append(tok)
                break
            size, callback, goto, expansion = arg
            if size:
                children = value_stack[-size:]
                del state_stack[-size:]
                del value_stack[-size:]
                value_stack.append(callback(children))
            elif expansion:
                # Single-child pass-through: the value stays, only the state changes.
                state_stack.pop()
            else:
                value_stack.append(callback([]))
            state_stack.append(states[state_stack[-1]][goto][1])
    eof = (
        _make_tok("$END", "", 1, 1, 1, "")
        if last is None
        else _make_tok("$END", "", last.line, last.end_column, last.end_column, last.file)
    )
    while True:
        row = states[state_stack[-1]]
        try:
            is_shift, arg = row["$END"]
        except KeyError:
            raise _SyntaxError(eof, {k for k in row if k.isupper()}) from None
        size, callback, goto, expansion = arg
        if size:
            children = value_stack[-size:]
            del state_stack[-size:]
            del value_stack[-size:]
            value_stack.append(callback(children))
        elif expansion:
            state_stack.pop()
        else:
            value_stack.append(callback([]))
        new_state = states[state_stack[-1]][goto][1]
        state_stack.append(new_state)
        if new_state == end:
            return value_stack[-1]


def _drive_interactive(tokens: Iterator[_Tok]) -> tuple:  # pragma: no cover
    from lark import Token

    parser = _lark().parse_interactive()
    last = None
    for tok in tokens:
        lt = Token(tok.type, str(tok), None, tok.line, tok.column, tok.end_line, tok.end_column)
        try:
            parser.feed_token(lt)
        except UnexpectedToken as exc:
            raise _SyntaxError(tok, set(exc.expected)) from None
        last = lt
    try:
        return parser.feed_eof(last)
    except UnexpectedToken as exc:
        raise _SyntaxError(_make_tok("$END", "", 1, 1, 1, ""), set(exc.expected)) from None


def _parse_statements(
    text: str, filename: str, first_line: int = 1, source: str | None = None
) -> tuple:
    """Parse ``text`` (starting at line ``first_line`` of the file ``source``) to
    a tuple of statements, raising ModesimError (one diagnostic) on bad syntax."""
    source = text if source is None else source
    try:
        return _drive(tokenize(text, filename, first_line))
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
            diag = _syntax_diagnostic(exc, source, filename)
        raise ModesimError(diag, source) from None


def _unclosed_before(text: str, filename: str, first_line: int, bad: _Tok) -> _Tok | None:
    """The innermost bracket still open at token ``bad`` if it was opened on an
    earlier line (then a forgotten closing bracket is the likely mistake)."""
    if bad.type == "$END":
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

    Raises :class:`ModesimError` with one diagnostic per statement that has a
    syntax error (``file:line:col``, expected tokens in plain words, a hint).
    """
    try:
        with gc_paused():
            statements = _parse_statements(source, filename)
    except ModesimError as first:
        raise _all_syntax_errors(source, filename, first) from None
    return Script(statements=statements, filename=filename, source=source)


def _all_syntax_errors(source: str, filename: str, first: ModesimError) -> ModesimError:
    """Re-parse statement by statement to report every syntax error, not just the
    first (falls back to the first when the split cannot isolate it)."""
    diags: list[Diagnostic] = []
    for start_line, chunk in _statement_chunks(source):
        if not chunk.strip():
            continue
        try:
            _parse_statements(chunk, filename, start_line, source)
        except ModesimError as exc:
            diags.extend(exc.diagnostics)
    if not diags:
        diags = list(first.diagnostics)
    return ModesimError(diags, source)


__all__ = [
    "GRAMMAR_FILE",
    "GRAMMAR_PACKAGE",
    "Script",
    "number_value",
    "parse_script",
]
