"""The parameter program: every numeric parameter value of a layout as a slot, the
slots in dependency order, their values, and what overrides do to them.

A slot ``elem.param`` (``x.value`` for a var, ``lambda0`` for the wavelength) holds an
expression, a constant or a rule of other slots (a component type's derived
parameters). :class:`Program` is kept in ``Model.program``: it implements
:class:`~modesim.model.core.ParameterProgram`, so :meth:`Model.with_overrides
<modesim.model.core.Model.with_overrides>` re-evaluates only what depends on the
overridden values and re-assembles the model.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import Any

from modesim.errors import Diagnostic, ModesimError, did_you_mean
from modesim.language._gc import gc_paused
from modesim.model.assemble import Structure, assemble
from modesim.model.core import Model, Value, unknown_parameter
from modesim.model.diagnostics import Report
from modesim.model.expressions import EvalError, dependency_order, evaluate, references
from modesim.model.slots import Slot
from modesim.model.values import format_value

__all__ = ["Program", "apply_overrides", "evaluate_slot", "evaluate_slots"]


def evaluate_slot(slot: Slot, values: dict[str, Any]) -> Diagnostic | None:
    """Evaluate one slot into ``values`` (skipped when a dependency is missing)."""
    for d in slot.deps:
        if d not in values:
            return None
    rule = slot.rule
    try:
        if rule is not None:
            try:
                values[slot.key] = rule(values)
            except LookupError:
                return None  # the rule cannot apply; its problem is reported elsewhere
        elif slot.expr is not None:
            refs = slot.refs
            values[slot.key] = evaluate(slot.expr, lambda nm: values[refs[nm.name]])
        elif not slot.missing:
            values[slot.key] = slot.const
    except EvalError as exc:
        return exc.diagnostic
    except TypeError:
        # Arithmetic on a value of the wrong type inside a derived rule (e.g. R given as
        # a pair): the type check of the given value reports it.
        return None
    return None


def evaluate_slots(
    slots: Mapping[str, Slot], report: Report
) -> tuple[tuple[str, ...], Mapping[str, tuple[str, ...]], dict[str, Any]]:
    """The dependency order of ``slots`` (cycles reported by name), each slot's
    dependents, and the values in that order."""
    deps = {k: s.deps for k, s in slots.items()}
    order, cycles = dependency_order(deps)
    for cycle in cycles:
        first = slots[cycle[0]]
        pos = first.pos
        nxt = cycle[1]
        # Point at the reference to the next member of the cycle.
        for nm in references(first.expr) if first.expr is not None else ():
            if first.refs.get(nm.name) == nxt:
                pos = nm.pos
                break
        report.error(
            "dependency cycle: " + " -> ".join(cycle),
            pos,
            "give one of these parameters a value that does not depend on the others",
        )
    dependents: dict[str, list[str]] = {}
    for k, ds in deps.items():
        for dkey in ds:
            dependents.setdefault(dkey, []).append(k)
    values: dict[str, Any] = {}
    for key in order:
        d = evaluate_slot(slots[key], values)
        if d is not None:
            report.add(d)
    return order, MappingProxyType({k: tuple(v) for k, v in dependents.items()}), values


@dataclass(frozen=True)
class Program:
    """The handle kept in ``Model.program``: slots in dependency order, their
    values, the overrides applied so far (``fixed``), and the structural part of the
    model."""

    slots: Mapping[str, Slot]
    order: tuple[str, ...]
    dependents: Mapping[str, tuple[str, ...]]
    values: Mapping[str, Any]
    fixed: frozenset[str]
    structure: Structure

    def slot_key(self, target: str) -> str | None:
        """Normalise an override/sweep target ('ITM.Rc', 'x', '&x', 'x.value',
        'lambda0', aliases) to a slot key, or None."""
        t = target.lstrip("&")
        if t in self.slots:
            return t
        if t in self.structure.var_names:
            return f"{t}.value"
        head, _, tail = t.partition(".")
        e = self.structure.by_name.get(head)
        if e is not None:
            p = e.spec.param(tail)
            if p is not None and f"{head}.{p.name}" in self.slots:
                return f"{head}.{p.name}"
        return None

    def _candidates(self) -> list[str]:
        return [k for k in self.slots if not k.endswith(".value")]

    # ------------------------------------------------- ParameterProgram protocol
    def apply(self, model: Model, overrides: Mapping[str, Value]) -> Model:
        """A new model with parameter values replaced and every dependent expression
        re-evaluated (see :func:`apply_overrides`); of the class of ``model``."""
        # Re-assembly allocates a model's worth of small acyclic objects: as the build.
        with gc_paused():
            return self._apply(model, overrides)

    def _apply(self, model: Model, overrides: Mapping[str, Value]) -> Model:
        new_values = dict(self.values)
        fixed = set(self.fixed)
        changed = []
        for target, value in overrides.items():
            key = self.slot_key(str(target))
            if key is None:
                raise ModesimError.at(
                    f"unknown parameter '{target}'",
                    None,
                    did_you_mean(str(target), [*self._candidates(), *self.structure.var_names])
                    or "targets are elem.param or a var name",
                )
            if isinstance(value, bool) or not isinstance(value, int | float | complex | tuple):
                try:
                    value = complex(value)
                    value = value.real if value.imag == 0 else value
                except (TypeError, ValueError):
                    raise ModesimError.at(
                        f"override {target} = {value!r} is not a number"
                    ) from None
            new_values[key] = value
            fixed.add(key)
            changed.append(key)
        # Everything downstream of an overridden slot, re-evaluated in dependency order.
        affected: set[str] = set()
        stack = list(changed)
        while stack:
            k = stack.pop()
            for dep in self.dependents.get(k, ()):
                if dep not in affected:
                    affected.add(dep)
                    stack.append(dep)
        diags: list[Diagnostic] = []
        for key in self.order:
            if key in affected and key not in fixed:
                d = evaluate_slot(self.slots[key], new_values)
                if d is not None:
                    diags.append(d)
        if diags:
            raise ModesimError(diags, self.structure.source_text)
        new = replace(self, values=MappingProxyType(new_values), fixed=frozenset(fixed))
        note = (
            " (with overrides "
            + ", ".join(f"{k}={format_value(v)}" for k, v in overrides.items())
            + ")"
        )
        return assemble(new.structure, new.values, new.fixed, new, note=note, like=model)

    def value(self, model: Model, target: str) -> Value:
        """The current value of ``target`` ('ITM.Rc', a var name, 'g1.w0', 'lambda0')."""
        key = self.slot_key(target)
        if key is None:
            raise unknown_parameter(target, [*self._candidates(), *self.structure.var_names])
        return self.values.get(key)

    def unit(self, model: Model, target: str) -> str:
        """The declared unit of ``target`` ('deg' for ITM.phi; a var's own units)."""
        key = self.slot_key(target)
        if key is None:
            raise unknown_parameter(target, list(self.slots))
        slot = self.slots[key]
        e = self.structure.by_name.get(slot.owner)
        if e is not None and e.spec.category == "variable":
            # A var states its own units (var D 0.001 units="1/m").
            return str(e.struct.get("units") or "")
        return slot.param.unit if slot.param is not None else ""


def apply_overrides(model: Model, overrides: Mapping[str, Value]) -> Model:
    """A new model with parameter values replaced and every dependent expression
    re-evaluated (e.g. ``{'ITM.Rc': 2.0, 'x': 3, 'lambda0': 1550e-9}``).

    Targets are ``elem.param`` (aliases accepted), a var name (``x``,
    ``x.value``) or ``lambda0``. Overridden values stay fixed in the returned
    model's later overrides. Raises :class:`ModesimError` for an unknown target or
    a value that fails the parameter's checks.
    """
    program = model.program
    if program is None:
        raise ModesimError.at("this model has no program: it was not built from a layout")
    return program.apply(model, overrides)
