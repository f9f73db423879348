"""Immutable syntax tree of a layout file.

The parser (:mod:`modesim.language.parser`) turns layout text into a
:class:`Script`: a tuple of statements, each either an :class:`ElementStmt`
(``KIND NAME args...``) or a :class:`CommandStmt` (``name(args...)``). Arguments
are :class:`Arg` (positional when ``key`` is None) holding an expression tree.
Every node carries the :class:`~modesim.errors.SourcePos` of its text so that
every later error can point at the offending token.

Nothing here knows what an element *means*: names such as ``m1.p1.o`` (a node),
``ITM.Rc`` (a parameter reference) or ``lin`` (an enum value) are all
:class:`Name`; the model builder interprets them according to the element
declarations in :mod:`modesim.elements`.
"""

from __future__ import annotations

from dataclasses import dataclass

from modesim.errors import SourcePos


@dataclass(frozen=True)
class Expr:
    """Base class of expression nodes."""

    pos: SourcePos


@dataclass(frozen=True)
class Number(Expr):
    """A numeric literal; ``value`` already includes any SI suffix (``1m`` -> 1e-3)
    and is an int, a float or (with a ``j`` suffix) a complex; ``text`` is the
    literal as written."""

    value: int | float | complex
    text: str


@dataclass(frozen=True)
class Name(Expr):
    """An identifier or dotted name: element, node, port, parameter reference,
    variable, constant (pi, c0, inf) or enum word (lin, x, none, true, ...)."""

    name: str


@dataclass(frozen=True)
class String(Expr):
    """A quoted string (quotes removed, backslash escapes resolved)."""

    value: str


@dataclass(frozen=True)
class Array(Expr):
    """``[a, b, ...]``."""

    items: tuple[Expr, ...]


@dataclass(frozen=True)
class Unary(Expr):
    """``-x`` or ``+x``; ``op`` is '-' or '+'."""

    op: str
    operand: Expr


@dataclass(frozen=True)
class Binary(Expr):
    """``a op b`` with ``op`` one of ``+ - * / // **``."""

    op: str
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Call(Expr):
    """A function call inside an expression, e.g. ``sqrt(2)``."""

    func: str
    args: tuple[Expr, ...]
    func_pos: SourcePos


@dataclass(frozen=True)
class Arg:
    """One argument of a statement: positional (``key is None``) or ``key=value``."""

    key: str | None
    value: Expr
    pos: SourcePos
    key_pos: SourcePos | None = None


@dataclass(frozen=True)
class ElementStmt:
    """``KIND NAME args...`` as written (``kind`` not yet resolved to a canonical
    element name)."""

    kind: str
    name: str
    args: tuple[Arg, ...]
    pos: SourcePos
    kind_pos: SourcePos
    name_pos: SourcePos


@dataclass(frozen=True)
class CommandStmt:
    """``name(args...)``."""

    name: str
    args: tuple[Arg, ...]
    pos: SourcePos
    name_pos: SourcePos


Statement = ElementStmt | CommandStmt


@dataclass(frozen=True)
class Script:
    """A parsed layout: statements in file order."""

    statements: tuple[Statement, ...]
    filename: str = "<string>"
    source: str = ""


def walk(expr: Expr):
    """Yield ``expr`` and every sub-expression (pre-order)."""
    stack = [expr]
    while stack:
        e = stack.pop()
        yield e
        if isinstance(e, Binary):
            stack.extend((e.right, e.left))
        elif isinstance(e, Unary):
            stack.append(e.operand)
        elif isinstance(e, Call):
            stack.extend(reversed(e.args))
        elif isinstance(e, Array):
            stack.extend(reversed(e.items))


def expr_text(expr: Expr) -> str:
    """Canonical text of an expression (for messages and the reference docs)."""
    if isinstance(expr, Number):
        return expr.text
    if isinstance(expr, Name):
        return expr.name
    if isinstance(expr, String):
        return repr(expr.value)
    if isinstance(expr, Array):
        return "[" + ", ".join(expr_text(i) for i in expr.items) + "]"
    if isinstance(expr, Unary):
        return expr.op + expr_text(expr.operand)
    if isinstance(expr, Binary):
        return f"({expr_text(expr.left)}{expr.op}{expr_text(expr.right)})"
    if isinstance(expr, Call):
        return f"{expr.func}(" + ", ".join(expr_text(a) for a in expr.args) + ")"
    raise TypeError(type(expr))
