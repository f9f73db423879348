"""Pass 3 of the build: one slot per numeric parameter, its references resolved.

A parameter's slot holds the expression written in the layout, the declared default,
or a rule of the component's type (:meth:`ComponentType.rules
<modesim.components.base.ComponentType.rules>`: a mirror's missing R from T and L, its
Rcx and Rcy from Rc). Each name in an expression is resolved to the slot it refers to
(:func:`ref_key`), a bad one reported with a suggestion.

A component's slots are made in the order of its type's plan
(:mod:`~modesim.model.plans`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any, NamedTuple

from modesim.components import ComponentType, component_type
from modesim.components.base import Rule
from modesim.constants import DEFAULT_LAMBDA0
from modesim.elements.spec import ParamSpec
from modesim.errors import SourcePos, did_you_mean
from modesim.language.syntax import Arg, Expr, Name
from modesim.model.binding import CommandUse, Declaration
from modesim.model.diagnostics import Report
from modesim.model.expressions import CONSTANTS, FUNCTIONS, references
from modesim.model.plans import ComponentPlan, component_plan
from modesim.model.topology import Names
from modesim.model.values import describe
from modesim.registry import COMMAND_TABLE

__all__ = ["Slot", "component_type_of", "make_slots", "ref_key"]

_LAMBDA = COMMAND_TABLE["lambda"].params[0]
_NO_REFS: Mapping[str, str] = MappingProxyType({})


class Slot(NamedTuple):
    """One numeric parameter value: from an expression (``expr``, with ``refs`` mapping
    each referenced name to a slot key), a ``rule`` of the slots ``deps`` (a component
    type's :class:`~modesim.components.base.Rule`, as a function of the slot values) or
    a constant (``const``).
    A ``missing`` slot has no value (its problem is reported elsewhere). (A named
    tuple: a layout has tens of thousands.)"""

    key: str
    owner: str
    param: ParamSpec | None
    expr: Expr | None = None
    const: Any = None
    rule: Callable[[Mapping[str, Any]], Any] | None = None
    deps: tuple[str, ...] = ()
    refs: Mapping[str, str] = _NO_REFS
    pos: SourcePos | None = None
    missing: bool = False


def component_type_of(decl: Declaration) -> ComponentType | None:
    """The type of a component declaration (None for any other element)."""
    return component_type(decl.spec.name) if decl.spec.category == "component" else None


def make_slots(
    names: Names,
    order: tuple[Declaration, ...],
    commands: Mapping[str, CommandUse],
    report: Report,
) -> tuple[dict[str, Slot], dict[str, ComponentPlan]]:
    """Every slot (the wavelength first, then each declaration's in file order) and
    each component's plan."""
    maker = _SlotMaker(names, report)
    lam = commands.get("lambda")
    lam_arg = lam.args.get("value") if lam else None
    if lam_arg is None:
        maker.slots["lambda0"] = Slot("lambda0", "", _LAMBDA, const=DEFAULT_LAMBDA0)
    else:
        maker.add("lambda0", "", _LAMBDA, lam_arg, DEFAULT_LAMBDA0)
    plans: dict[str, ComponentPlan] = {}
    for d in order:
        ctype = component_type_of(d)
        if ctype is None:
            for p in d.spec.params:
                if p.numeric:
                    maker.add(f"{d.name}.{p.name}", d.name, p, d.args.get(p.name), p.default)
            continue
        plans[d.name] = maker.component(d, ctype)
    return maker.slots, plans


class _SlotMaker:
    """Pass 3's state: the slots made so far, in order."""

    def __init__(self, names: Names, report: Report):
        self.names = names
        self.report = report
        self.slots: dict[str, Slot] = {}

    def add(self, key: str, owner: str, p: ParamSpec, arg: Arg | None, default: Any) -> None:
        """The slot of an argument's expression, or of the default when not given."""
        if arg is None:
            # Missing required parameter (already reported): no value.
            self.slots[key] = (
                Slot(key, owner, p, missing=True)
                if p.required
                else Slot(key, owner, p, const=default)
            )
            return
        refs: dict[str, str] = {}
        ok = True
        for nm in references(arg.value):
            if nm.name in refs:
                continue
            target = ref_key(self.names, nm, self.report)
            if target is None:
                ok = False
            else:
                refs[nm.name] = target
        # An unresolvable reference (already reported) keeps the slot out of evaluation.
        self.slots[key] = Slot(
            key,
            owner,
            p,
            expr=arg.value if ok else None,
            deps=tuple(dict.fromkeys(refs.values())),
            refs=MappingProxyType(refs),
            pos=arg.value.pos,
            missing=not ok,
        )

    def component(self, d: Declaration, ctype: ComponentType) -> ComponentPlan:
        """A component's slots, as its type's plan for its given arguments says."""
        plan = component_plan(ctype, d.given)
        for problem in plan.problems:
            arg = d.args.get(problem.param) if problem.param is not None else None
            pos = (arg.key_pos or arg.pos) if arg is not None else d.pos
            self.report.error(f"{describe(d.spec, d.name)}: {problem.message}", pos, problem.hint)
        for p, rule in plan.slots:
            if rule is None:
                self.add(f"{d.name}.{p.name}", d.name, p, d.args.get(p.name), p.default)
            else:
                self._rule(d, rule, p)
        return plan

    def _rule(self, d: Declaration, rule: Rule, p: ParamSpec) -> None:
        key = f"{d.name}.{rule.target}"
        if not rule.deps:
            # A constant: computed once.
            try:
                self.slots[key] = Slot(key, d.name, p, const=rule.compute({}))
            except LookupError:
                self.slots[key] = Slot(key, d.name, p, missing=True)
            return
        deps = tuple(f"{d.name}.{dep}" for dep in rule.deps)
        self.slots[key] = Slot(key, d.name, p, rule=_bound(rule, deps), deps=deps)


def _bound(rule: Rule, keys: tuple[str, ...]) -> Callable[[Mapping[str, Any]], Any]:
    """``rule`` as a function of the slot values, its deps read at ``keys``."""
    compute = rule.compute
    if len(keys) == 1:
        ((name,), (key,)) = rule.deps, keys
        return lambda values: compute({name: values[key]})
    pairs = tuple(zip(rule.deps, keys, strict=True))
    return lambda values: compute({n: values[k] for n, k in pairs})


def ref_key(names: Names, nm: Name, report: Report) -> str | None:
    """The slot a name in an expression refers to (reporting a bad one)."""
    parts = nm.name.split(".")
    head = parts[0]
    d = names.get(head)
    if len(parts) == 1:
        if d is not None and d.spec.category == "variable":
            return f"{head}.value"
        if d is not None:
            example = next((p.name for p in d.spec.params if p.numeric), None)
            report.error(
                f"'{head}' is a {d.spec.name}, not a number",
                nm.pos,
                f"reference one of its parameters, e.g. {head}.{example}" if example else None,
            )
            return None
        if head in FUNCTIONS:
            report.error(f"'{head}' is a function, not a value", nm.pos, f"call it: {head}(...)")
            return None
        report.error(
            f"unknown name '{head}'",
            nm.pos,
            report.suggest(
                head,
                lambda: [
                    *names.of_category("variable"),
                    *(k for k in CONSTANTS if k.islower()),
                    *names.decls,
                ],
            )
            or f"define it with 'var {head} VALUE', or reference a parameter as elem.param",
        )
        return None
    if d is None:
        report.error(
            f"unknown element '{head}' in '{nm.name}'",
            nm.pos,
            report.suggest(head, lambda: names.decls),
        )
        return None
    if len(parts) > 2:
        if d.spec.category == "component" and parts[1] in d.spec.ports:
            report.error(f"'{nm.name}' is a node, not a number", nm.pos)
        else:
            report.error(
                f"'{nm.name}' is not a parameter reference",
                nm.pos,
                "references are elem.param, e.g. m1.R",
            )
        return None
    pname = parts[1]
    if d.spec.category == "variable" and pname == "value":
        return f"{head}.value"
    p = d.spec.param(pname)
    if p is not None and p.numeric:
        return f"{head}.{p.name}"
    if pname in d.spec.derived:
        return f"{head}.{pname}"
    if p is not None:
        report.error(f"'{nm.name}' is not a number (it is a {p.type})", nm.pos)
        return None
    if d.spec.category == "component" and pname in d.spec.ports:
        report.error(f"'{nm.name}' is a port, not a number", nm.pos)
        return None
    numeric = [q.name for q in d.spec.params if q.numeric] + list(d.spec.derived)
    report.error(
        f"{d.spec.name} '{head}' has no parameter '{pname}'",
        nm.pos,
        did_you_mean(pname, numeric)
        or ("parameters: " + ", ".join(numeric) if numeric else "it has no parameters"),
    )
    return None
