"""What a component type makes of the arguments a layout gave one of its components:
the rules that derive the others, the order of the component's slots and the problems
with the choice of arguments. It depends only on the kind and the set of given
arguments, so it is worked out once per pair (a layout of a thousand mirrors, each
given R and T, asks its type once).

Slot order (which names the first member of a dependency cycle, as the layout reads):
the component's plain parameters in declaration order, then those its type can derive
(given or not, e.g. R, T and L), then those derived from others (L = 1 - R - T), then
the derived parameters beyond the declaration (Rcx, Rcy).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

from modesim.components import ComponentType
from modesim.components.base import Problem, Rule
from modesim.elements.spec import ParamSpec

__all__ = ["ComponentPlan", "component_plan"]


@dataclass(frozen=True)
class ComponentPlan:
    """The plan of a component of ``type`` given the arguments ``given``.

    ``slots`` lists each numeric parameter in slot order with the rule that fills it
    (None: the argument or the default); ``problems`` are the type's
    :meth:`~ComponentType.argument_problems`; ``targets`` the parameters the rules
    fill, ``added`` the rules of parameters beyond the declaration; ``relaxed`` the
    parameters not given whose range the type checks itself
    (:meth:`~ComponentType.relaxed_domain`); ``checks`` whether the type has a
    :meth:`~ComponentType.check` of its own."""

    type: ComponentType
    given: frozenset[str]
    rules: tuple[Rule, ...]
    slots: tuple[tuple[ParamSpec, Rule | None], ...]
    problems: tuple[Problem, ...]
    targets: frozenset[str]
    added: tuple[Rule, ...]
    relaxed: frozenset[str]
    checks: bool

    def relaxed_with(self, overridden: frozenset[str]) -> frozenset[str]:
        """:attr:`relaxed` when the parameters ``overridden`` are set by overrides."""
        if not overridden:
            return self.relaxed
        given = self.given | overridden
        return frozenset(
            p.name
            for p in self.type.spec.params
            if p.numeric and p.name not in self.given and self.type.relaxed_domain(p.name, given)
        )


@cache
def _derivable(ctype: ComponentType) -> frozenset[str]:
    """The declared parameters the type fills itself when none is given."""
    return frozenset(r.target for r in ctype.rules(frozenset()) if r.param is None)


@cache
def component_plan(ctype: ComponentType, given: frozenset[str]) -> ComponentPlan:
    """The plan of a component of ``ctype`` given ``given`` (cached: rules are
    immutable and their computations pure)."""
    rules = ctype.rules(given)
    by_target = {r.target: r for r in rules}
    derivable = _derivable(ctype) | {r.target for r in rules if r.param is None}
    numeric = [p for p in ctype.spec.params if p.numeric]
    plain = [p for p in numeric if p.name not in derivable]
    own = [
        p
        for p in numeric
        if p.name in derivable and not (p.name in by_target and by_target[p.name].deps)
    ]
    slots: list[tuple[ParamSpec, Rule | None]] = [
        (p, by_target.get(p.name)) for p in (*plain, *own)
    ]
    for rule in rules:
        if rule.deps and rule.param is None:
            declared = ctype.spec.param(rule.target)
            if declared is None:
                raise TypeError(f"{ctype}: a rule of the undeclared parameter {rule.target!r}")
            slots.append((declared, rule))
    slots += [(rule.param, rule) for rule in rules if rule.param is not None]
    return ComponentPlan(
        type=ctype,
        given=given,
        rules=rules,
        slots=tuple(slots),
        problems=ctype.argument_problems(given),
        targets=frozenset(r.target for r in rules),
        added=tuple(r for r in rules if r.param is not None),
        relaxed=frozenset(
            p.name for p in numeric if p.name not in given and ctype.relaxed_domain(p.name, given)
        ),
        checks=type(ctype).check is not ComponentType.check,
    )
