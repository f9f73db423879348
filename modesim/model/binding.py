"""Pass 1 of the build: statements to declarations.

Element kinds and command names are looked up in the registry (did-you-mean on a
miss), names checked (unique, not reserved, no '.'), and each statement's arguments
bound to its declaration's parameters: positional ones in declaration order (skipping
keyword-only ones, extra ones to the varargs), then keywords and their aliases, then the
required ones that are missing.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import NamedTuple

from modesim.elements.commands import ANALYSES
from modesim.elements.spec import ElementSpec
from modesim.errors import SourcePos, did_you_mean
from modesim.language.syntax import Arg, CommandStmt, ElementStmt, Script
from modesim.model.diagnostics import Report
from modesim.model.expressions import CONSTANTS
from modesim.model.values import describe
from modesim.registry import (
    COMMAND_TABLE,
    ELEMENTS,
    FINESSE_UNSUPPORTED,
    command_spec,
    element_spec,
)

__all__ = [
    "RESERVED_NAMES",
    "CommandUse",
    "Declaration",
    "Declared",
    "bind",
    "declare",
]

#: Names an element may not take: the language's constants and the wavelength.
RESERVED_NAMES = frozenset(CONSTANTS) | {"lambda0"}


class Declaration(NamedTuple):
    """An element statement (or a space made by ``link()``) with its arguments bound:
    ``args`` maps a canonical parameter name to the argument that gave it.

    (An immutable record as a named tuple: a layout has thousands, and a frozen
    dataclass takes several times longer to make.)"""

    name: str
    spec: ElementSpec
    args: Mapping[str, Arg]
    varargs: tuple[Arg, ...]
    pos: SourcePos | None

    @property
    def given(self) -> frozenset[str]:
        """The canonical names of the parameters written in the layout."""
        return frozenset(self.args)


@dataclass(frozen=True, eq=False)
class CommandUse:
    """A command statement with its arguments bound."""

    spec: ElementSpec
    stmt: CommandStmt
    args: Mapping[str, Arg]
    varargs: tuple[Arg, ...]


@dataclass(frozen=True)
class Declared:
    """The result of pass 1: declarations by name, statements in file order (those that
    failed left out) and the singular commands by name."""

    decls: Mapping[str, Declaration]
    sequence: tuple[Declaration | CommandUse, ...]
    commands: Mapping[str, CommandUse]


def declare(script: Script, report: Report) -> Declared:
    """Look up and bind every statement of ``script`` (pass 1)."""
    decls: dict[str, Declaration] = {}
    sequence: list[Declaration | CommandUse] = []
    commands: dict[str, CommandUse] = {}
    analysis_seen: CommandUse | None = None
    for stmt in script.statements:
        if isinstance(stmt, ElementStmt):
            decl = _declare_element(stmt, decls, report)
            if decl is not None:
                decls[decl.name] = decl
                sequence.append(decl)
            continue
        spec = command_spec(stmt.name)
        if spec is None:
            _unknown_command(stmt, report)
            continue
        args, varargs = bind(spec, stmt.args, f"{spec.name}()", stmt.name_pos, report)
        cmd = CommandUse(spec, stmt, args, varargs)
        if spec.name in ANALYSES:
            if analysis_seen is not None:
                first = analysis_seen.stmt.name_pos
                report.error(
                    f"a second analysis '{spec.name}()'",
                    stmt.name_pos,
                    f"only one of xaxis/x2axis/x3axis/noxaxis is allowed; the first is "
                    f"'{analysis_seen.spec.name}()' at line {first.line}",
                )
                continue
            analysis_seen = cmd
        elif spec.singular and spec.name in commands:
            first = commands[spec.name].stmt.name_pos
            report.error(
                f"'{spec.name}()' given twice",
                stmt.name_pos,
                f"keep one; the first is at line {first.line}",
            )
            continue
        if spec.singular:
            commands[spec.name] = cmd
        sequence.append(cmd)
    return Declared(MappingProxyType(decls), tuple(sequence), MappingProxyType(commands))


def _unknown_command(stmt: CommandStmt, report: Report) -> None:
    if element_spec(stmt.name) is not None:
        report.error(
            f"'{stmt.name}' is an element, not a command",
            stmt.name_pos,
            f"declare it as '{stmt.name} NAME args...'",
        )
    elif stmt.name in FINESSE_UNSUPPORTED:
        report.error(
            f"'{stmt.name}' is a FINESSE 3 command that modesim does not support",
            stmt.name_pos,
            "modesim computes the steady-state carrier and RF sidebands; remove "
            "the line (commands: " + ", ".join(COMMAND_TABLE) + ")",
        )
    else:
        report.error(
            f"unknown command '{stmt.name}'",
            stmt.name_pos,
            did_you_mean(stmt.name, list(COMMAND_TABLE)) or "commands: " + ", ".join(COMMAND_TABLE),
        )


def _element_names() -> str:
    return ", ".join({id(s): s.name for s in ELEMENTS.values()}.values())


def _declare_element(
    stmt: ElementStmt, decls: Mapping[str, Declaration], report: Report
) -> Declaration | None:
    spec = element_spec(stmt.kind)
    if spec is None:
        if command_spec(stmt.kind) is not None:
            report.error(
                f"'{stmt.kind}' is a command, not an element",
                stmt.kind_pos,
                f"write it as '{stmt.kind}(...)' with its arguments in parentheses",
            )
        elif stmt.kind in FINESSE_UNSUPPORTED:
            report.error(
                f"'{stmt.kind}' is a FINESSE 3 element that modesim does not support",
                stmt.kind_pos,
                "modesim's elements: " + _element_names(),
            )
        else:
            report.error(
                f"unknown element '{stmt.kind}'",
                stmt.kind_pos,
                did_you_mean(stmt.kind, list(ELEMENTS)) or "elements: " + _element_names(),
            )
        return None
    name = stmt.name
    if "." in name:
        report.error(
            f"element name '{name}' contains '.'",
            stmt.name_pos,
            "names are letters, digits and '_'; '.' separates ports and parameters",
        )
        return None
    if name in RESERVED_NAMES:
        report.error(f"'{name}' is a reserved name", stmt.name_pos, "choose another name")
        return None
    if name in decls:
        first = decls[name]
        where = f" at line {first.pos.line}" if first.pos else ""
        report.error(
            f"duplicate name '{name}'",
            stmt.name_pos,
            f"'{name}' is already a {first.spec.name}{where}; names must be unique",
        )
        return None
    args, varargs = bind(spec, stmt.args, describe(spec, name), stmt.name_pos, report)
    return Declaration(name, spec, args, varargs, stmt.name_pos)


def bind(
    spec: ElementSpec, args: tuple[Arg, ...], what: str, where: SourcePos, report: Report
) -> tuple[Mapping[str, Arg], tuple[Arg, ...]]:
    """Match arguments to parameters: positional in declaration order (skipping
    keyword-only ones, extra ones to varargs), then keywords (and aliases). ``what``
    names the statement in messages, ``where`` is its position."""
    positional = spec.positional
    bound: dict[str, Arg] = {}
    varargs: list[Arg] = []
    i = 0
    keyword_seen = False
    for arg in args:
        if arg.key is None:
            if keyword_seen:
                report.error(
                    "positional argument after a keyword argument",
                    arg.pos,
                    "give positional arguments first, or write this one as key=value",
                )
                continue
            if i < len(positional):
                bound[positional[i].name] = arg
                i += 1
            elif spec.varargs is not None:
                varargs.append(arg)
            else:
                names = ", ".join(p.name for p in positional) or "none"
                n = len(positional)
                report.error(
                    f"too many positional arguments: {what} takes {n} ({names})",
                    arg.pos,
                    "remove it, or name it as key=value",
                )
            continue
        keyword_seen = True
        p = spec.param(arg.key)
        if p is None:
            report.error(
                f"unknown parameter '{arg.key}' of {spec.name}",
                arg.key_pos,
                did_you_mean(arg.key, list(spec.keywords))
                or (
                    f"{spec.name} takes: " + ", ".join(q.name for q in spec.params)
                    if spec.params
                    else f"{spec.name} takes no keyword arguments"
                ),
            )
            continue
        if p.name in bound:
            report.error(
                f"parameter '{p.name}' given twice",
                arg.key_pos,
                f"it is already set at column {bound[p.name].pos.column}",
            )
            continue
        bound[p.name] = arg
    for p in spec.params:
        if p.required and p.name not in bound:
            unit = f" ({p.unit})" if p.unit else ""
            report.error(
                f"{what}: missing required parameter '{p.name}'",
                where,
                f"add {p.name}=...{unit}: {p.doc}" if p.doc else f"add {p.name}=...",
            )
    return MappingProxyType(bound), tuple(varargs)
