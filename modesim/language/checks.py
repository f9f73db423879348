"""Checks of layout text beyond its grammar, for the parser: number literals beyond
the range of a double, a NUL character (a binary file), expressions nested too deeply
for the passes that walk them, and a file of which no line is a statement (not a
layout: its text is not echoed in the messages); and the split of a file into
statements for reporting every syntax error, and into a leading block checked first."""

from __future__ import annotations

import cmath
import sys
from collections.abc import Iterator

from modesim.errors import Diagnostic, ModesimError, SourcePos
from modesim.language.syntax import Array, Binary, Call, Expr, Name, Number, String, Unary

#: After this many errors the rest of a file is not checked: neither parsed after this
#: many syntax errors nor built after this many errors in its leading block (a file with
#: an error on each of its 100,000 lines is reported in a second, not in a minute).
MAX_ERRORS = 40
#: A layout longer than this many lines is first checked by a leading block of about as
#: many lines (:func:`leading_block`), so that a file full of errors stops early.
LEADING_BLOCK_LINES = 1000

__all__ = [
    "LEADING_BLOCK_LINES",
    "MAX_ERRORS",
    "MAX_EXPR_DEPTH",
    "MAX_LITERAL",
    "leading_block",
    "not_a_layout",
    "not_a_layout_error",
    "nul_error",
    "number_value",
    "statement_chunks",
    "too_deep",
]

#: SI suffixes of KatScript numbers, as decimal exponents (exact decimal scaling).
SI_EXPONENTS = {"p": -12, "n": -9, "u": -6, "m": -3, "k": 3, "M": 6, "G": 9, "T": 12}


#: The deepest expression accepted (nested brackets, calls, unary signs and chained
#: operators each add a level). Far beyond any real layout; it keeps every later pass
#: (evaluation, messages, pickling for worker processes) far from Python's recursion
#: limit.
MAX_EXPR_DEPTH = 100


def nul_error(source: str, i: int, filename: str) -> ModesimError:
    """A NUL character at offset ``i``: the file is binary, not a layout (no source
    line is shown: it is not text)."""
    line = source.count("\n", 0, i) + 1
    col = i - (source.rfind("\n", 0, i) + 1) + 1
    return ModesimError(
        Diagnostic(
            "NUL character (byte 0) in the layout: this is a binary file, not a layout",
            SourcePos(filename, line, col, line, col + 1),
            "pass a layout text file (.kat); remove the NUL if it is one",
        )
    )


def too_deep(expr: Expr) -> Diagnostic | None:
    """A diagnostic at the first sub-expression of ``expr`` nested deeper than
    :data:`MAX_EXPR_DEPTH` (iterative: the tree may be thousands of levels deep)."""
    if isinstance(expr, Number | Name | String):
        return None  # the vast majority of arguments
    stack = [(expr, 1)]
    while stack:
        e, depth = stack.pop()
        if depth > MAX_EXPR_DEPTH:
            return Diagnostic(
                f"expression nested too deeply (more than {MAX_EXPR_DEPTH} levels of "
                "brackets, calls, signs or chained operators)",
                e.pos,
                "split it into several var statements",
            )
        if isinstance(e, Binary):
            stack.append((e.left, depth + 1))
            stack.append((e.right, depth + 1))
        elif isinstance(e, Unary):
            stack.append((e.operand, depth + 1))
        elif isinstance(e, Call):
            stack.extend((a, depth + 1) for a in e.args)
        elif isinstance(e, Array):
            stack.extend((a, depth + 1) for a in e.items)
    return None


def not_a_layout(filename: str) -> bool:
    """Whether a file of which no statement parses is rather not a layout at all
    (then its text is not echoed: it may be any file, such as /etc/passwd): a file
    (not ``<string>`` text) whose name does not end in ``.kat``."""
    return not filename.startswith("<") and not filename.endswith(".kat")


def not_a_layout_error(filename: str, first: Diagnostic, n: int) -> ModesimError:
    pos = first.pos
    where = f" (the first problem is at line {pos.line}, column {pos.column})" if pos else ""
    return ModesimError(
        Diagnostic(
            f"'{filename}' is not a layout: none of its {n} line(s) is an element "
            f"statement or a command{where}",
            None,
            "pass a layout file (KIND NAME args... and name(args...) lines), e.g. "
            "configs/examples/fabry_perot.kat",
        )
    )


#: The largest magnitude of a number literal: the largest finite double.
MAX_LITERAL = sys.float_info.max
#: Digits of the largest integer literal (10**309 > MAX_LITERAL); checked before the
#: conversion, which for a long enough string is slow (and refused by Python).
_MAX_INT_DIGITS = 309
_BIG_NUMBER_HINT = "numbers must be finite, at most about 1.8e308 in magnitude"


def number_value(text: str) -> int | float | complex:
    """The value of a KatScript number literal (``'1.5m'`` -> 0.0015, ``'2j'`` -> 2j).

    The SI suffix scales by an exact decimal exponent, so ``1.5m`` equals the
    float ``1.5e-3`` bit for bit. A literal beyond the range of a double (``1e999``,
    a 400-digit integer) raises ValueError: it would become inf (or an integer no
    float holds) without the user having written ``inf``.
    """
    s = text.replace("_", "")
    value: int | float | complex
    if s[-1] in "jJ":
        value = complex(0.0, float(s[:-1]))
    elif s[-1] in SI_EXPONENTS:
        value = float(f"{s[:-1]}e{SI_EXPONENTS[s[-1]]}")
    elif any(c in s for c in ".eE"):
        value = float(s)
    else:
        if len(s.lstrip("0")) > _MAX_INT_DIGITS or int(s) > MAX_LITERAL:
            raise ValueError(f"number '{_clip(text)}' is too large")
        return int(s)
    if not cmath.isfinite(value):
        raise ValueError(f"number '{_clip(text)}' is too large (it overflows to inf)")
    return value


def _clip(text: str, width: int = 24) -> str:
    """``text`` shortened for a message (a 400-digit literal is not repeated whole)."""
    return text if len(text) <= width else f"{text[:10]}...{text[-6:]} ({len(text)} characters)"


def statement_chunks(source: str) -> Iterator[tuple[int, str]]:
    """Split ``source`` into (first line number, text) chunks, lazily, one per top-level
    statement line group (a newline inside brackets does not end a chunk)."""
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
                yield start_line, "".join(buf)
                buf = []
                start_line = line
        i += 1
    if buf:
        yield start_line, "".join(buf)


def leading_block(source: str, lines: int = LEADING_BLOCK_LINES) -> tuple[str, int] | None:
    """The first whole statements of ``source`` that span at least ``lines`` lines, and
    the number of the line after them; None when the file is not longer than that (the
    split is lazy: a 100,000-line file is scanned for its first block only)."""
    parts: list[str] = []
    for start_line, chunk in statement_chunks(source):
        if start_line > lines:
            return "".join(parts), start_line
        parts.append(chunk)
    return None
