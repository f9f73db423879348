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
"""

from __future__ import annotations

from types import MappingProxyType

from modesim.errors import ModesimError
from modesim.language._gc import gc_paused
from modesim.language.syntax import Script
from modesim.model.assemble import Entry, Structure, assemble, assembly_problems
from modesim.model.binding import declare
from modesim.model.commands import interpret_commands
from modesim.model.core import Model
from modesim.model.diagnostics import Report, sorted_diagnostics
from modesim.model.program import Program, apply_overrides, evaluate_slots
from modesim.model.slots import make_slots
from modesim.model.structure import resolve_structure
from modesim.model.topology import connect
from modesim.model.values import coerce_value

__all__ = ["apply_overrides", "build_model", "coerce_value"]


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
    ``filename:line:col`` and a suggestion."""
    from modesim.language.parser import parse_script

    return build_model(parse_script(text, filename), text, filename)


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
