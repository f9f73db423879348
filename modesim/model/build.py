"""Syntax tree -> validated, fully evaluated :class:`~modesim.model.core.Model`.

:func:`build_model` runs the passes in order, collecting *every* problem before
raising one :class:`~modesim.errors.ModesimError`:

1. declarations (:mod:`~modesim.model.binding`): element kinds and command names
   looked up in the registry (did-you-mean on a miss), duplicate and reserved names,
   arguments bound to parameters (positional order, keywords, aliases, missing
   required ones);
2. topology (:mod:`~modesim.model.topology`), in file order as FINESSE 3: ``space``
   statements and ``link(...)`` commands join ports (unknown component or port, a port
   connected twice);
3. parameter slots (:mod:`~modesim.model.slots`): every numeric parameter of every
   element is a slot ``elem.param`` (``x.value`` for a var, ``lambda0`` for the
   wavelength) holding an expression, a default or a rule of the component's type
   (a mirror's missing R/T/L, Rcx/Rcy from Rc); references are resolved;
4. evaluation (:mod:`~modesim.model.program`, modesim's evaluator, never Python
   eval): the slots sorted in dependency order, cycles reported by name;
5. the non-numeric parameters (:mod:`~modesim.model.structure`: nodes, enums,
   strings) and the run commands (:mod:`~modesim.model.commands`: modes, tem, axes,
   trace_config);
6. assembly (:mod:`~modesim.model.assemble`): types, units and ranges checked, each
   component type's own checks (R + T + L = 1), gauss q computed, detectors made.

The slots and the structural part are kept in ``Model.program``
(:class:`~modesim.model.program.Program`) so that :meth:`Model.with_overrides
<modesim.model.core.Model.with_overrides>` re-evaluates only what depends on the
overridden values and re-assembles the model.

:func:`model_from_text` parses a long layout in two parts and refuses it on the first
when that already holds :data:`~modesim.language.checks.MAX_ERRORS` problems of
statements that stand alone (:mod:`~modesim.model.standalone`: problems no later line
can take back), so that a file full of errors is reported without being read whole.
"""

from __future__ import annotations

from dataclasses import replace
from types import MappingProxyType

from modesim.errors import Diagnostic, ModesimError
from modesim.language._gc import gc_paused
from modesim.language.checks import LEADING_BLOCK_LINES, MAX_ERRORS, leading_block
from modesim.language.syntax import Script
from modesim.model.assemble import Entry, Structure, assemble, assembly_problems
from modesim.model.binding import declare
from modesim.model.commands import interpret_commands
from modesim.model.core import Model
from modesim.model.diagnostics import Report, sorted_diagnostics
from modesim.model.program import Program, apply_overrides, evaluate_slots
from modesim.model.slots import make_slots
from modesim.model.standalone import Following, standalone_statements
from modesim.model.structure import resolve_structure
from modesim.model.topology import connect
from modesim.model.values import coerce_value

__all__ = [
    "apply_overrides",
    "build_model",
    "coerce_value",
    "model_from_text",
    "standalone_problems",
]


def build_model(
    syntax_tree: Script, source_text: str | None = None, filename: str | None = None
) -> Model:
    """Build a validated, fully evaluated :class:`Model` from a parsed layout.

    Raises :class:`ModesimError` carrying every problem found (each with its
    position and a suggestion).
    """
    source = source_text if source_text is not None else syntax_tree.source
    fname = filename if filename is not None else syntax_tree.filename
    with gc_paused():
        return _build(syntax_tree, source, fname)


def model_from_text(text: str, filename: str = "<string>") -> Model:
    """Parse and build a layout given as text (``filename`` labels its diagnostics).

    Raises :class:`ModesimError` listing every syntax or validation problem, each with
    ``filename:line:col`` and a suggestion. A file longer than
    :data:`~modesim.language.checks.LEADING_BLOCK_LINES` lines is parsed in two parts:
    when the first already has :data:`~modesim.language.checks.MAX_ERRORS` errors that
    the rest cannot take back (:func:`standalone_problems`), those are reported and the
    rest is not checked. (Parsing and building cost about 0.2 ms a line: a 100,000-line
    file with an error on every line would take 20 s to list errors nobody reads beyond
    the first screen.)"""
    from modesim.language.parser import parse_rest, parse_script

    if text.startswith("\ufeff"):
        text = text[1:]  # a byte order mark (parse_script ignores it too)
    block = leading_block(text)
    if block is None:
        return build_model(parse_script(text, filename), text, filename)
    head_text, next_line = block
    try:
        head = parse_script(head_text, filename)
    except ModesimError:
        # Syntax errors in the first part: the parser reports the file's (and stops
        # after as many).
        return build_model(parse_script(text, filename), text, filename)
    found = _leading_problems(head, text[len(head_text) :])
    if len(found) >= MAX_ERRORS:
        raise ModesimError((*found[:MAX_ERRORS], _stopped(found, text, next_line)), text)
    return build_model(parse_rest(head, text), text, filename)


#: The part of the leading block checked first (:func:`_leading_problems`).
_SAMPLE = 8


def _leading_problems(head: Script, rest: str) -> tuple[Diagnostic, ...]:
    """:func:`standalone_problems` of ``head`` when its first eighth already has enough
    of them to reach :data:`~modesim.language.checks.MAX_ERRORS` over the whole
    block at the same rate, else none: a valid layout then pays the build of an eighth
    of its first block (about 20 ms), not of all of it (a fifth of a 5,000-line
    layout's build)."""
    after = Following.of(rest)
    sample = leading_block(head.source, LEADING_BLOCK_LINES // _SAMPLE)
    if sample is not None:
        text, next_line = sample
        part = tuple(st for st in head.statements if st.pos.line < next_line)
        found = standalone_problems(
            replace(head, statements=part, source=text),
            Following.of(head.source[len(text) :]) | after,
        )
        if len(found) * _SAMPLE < MAX_ERRORS:
            return ()
    return standalone_problems(head, after)


def _stopped(found: tuple[Diagnostic, ...], text: str, next_line: int) -> Diagnostic:
    """The last diagnostic of a file checked up to ``next_line``."""
    rest = text.count("\n") + (not text.endswith("\n")) - next_line + 1
    last = next_line - 1
    return Diagnostic(
        f"stopped after {MAX_ERRORS} of the {len(found)} errors in the statements of lines "
        f"1-{last} that stand alone (whose values and checks need no other line): the "
        f"{rest} line(s) from line {next_line} on were not checked, nor were the "
        f"statements of lines 1-{last} that refer to other elements",
        None,
        "fix these first; then the whole file is checked",
    )


def standalone_problems(script: Script, rest: str | Following = "") -> tuple[Diagnostic, ...]:
    """The problems of the statements of ``script`` that stand alone
    (:func:`~modesim.model.standalone.standalone_statements`; ``rest``: the text after
    ``script``, empty when it is the whole file, or what it does to them), sorted by
    position.

    The rest of the file cannot take these back, so each of them is also a problem of
    the whole file, and a file with many of them can be refused early."""
    alone = standalone_statements(script.statements, rest)
    if not alone:
        return ()
    try:
        build_model(replace(script, statements=alone))
    except ModesimError as exc:
        return exc.diagnostics
    return ()


def _build(script: Script, source: str, filename: str) -> Model:
    report = Report()
    declared = declare(script, report)
    topology = connect(declared, report)
    names = topology.names
    slots, plans = make_slots(names, topology.order, declared.commands, report)
    order, dependents, values = evaluate_slots(slots, report)
    struct, extra = resolve_structure(topology, report)
    commands = interpret_commands(declared.sequence, names, values, report)
    entries = tuple(
        Entry(
            d.name,
            d.spec,
            d.pos,
            d.args,
            struct[d.name],
            extra.get(d.name, MappingProxyType({})),
            plans.get(d.name),
        )
        for d in topology.order
    )
    structure = Structure(
        entries=entries,
        links=topology.links,
        commands=commands,
        lambda_pos=slots["lambda0"].pos,
        source_text=source,
        source_file=filename,
    )
    program = Program(
        slots=MappingProxyType(slots),
        order=order,
        dependents=dependents,
        values=MappingProxyType(values),
        fixed=frozenset(),
        structure=structure,
    )
    if report:
        # Assembly checks need every value; report what we have so far, plus any
        # assembly problems of the elements whose values are all known.
        problems = assembly_problems(structure, values)
        raise ModesimError(sorted_diagnostics(report.items + problems), source)
    return assemble(structure, values, frozenset(), program)
