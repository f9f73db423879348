"""The non-numeric parameters of every element and command: enums, booleans, strings,
nodes, cavity sources, element names and sweep targets, each checked against its
declaration (a node or port through the one resolver of :mod:`~modesim.model.topology`,
a parameter through :func:`~modesim.model.slots.ref_key`)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any

from modesim.elements.spec import ElementSpec, ParamSpec
from modesim.errors import did_you_mean
from modesim.language.syntax import Arg, Expr, Name, Number, String, expr_text
from modesim.model.binding import Declaration
from modesim.model.detector_expr import detector_expression
from modesim.model.diagnostics import Report
from modesim.model.expressions import CONSTANTS
from modesim.model.slots import ref_key
from modesim.model.topology import Names, Topology, cavity_source, is_space, node_ref

__all__ = ["NOTHING", "element_ref", "param_ref", "resolve_structure", "struct_value"]

#: "No value": what a failed look-up returns where None is a valid value.
NOTHING: Any = object()


def resolve_structure(
    topology: Topology, report: Report
) -> tuple[dict[str, Mapping[str, Any]], dict[str, Mapping[str, Any]]]:
    """Each declaration's non-numeric parameter values (a space's ports included) and
    its varargs-derived values (a gouy detector's spaces)."""
    names = topology.names
    struct: dict[str, Mapping[str, Any]] = {}
    extra: dict[str, Mapping[str, Any]] = {}
    for d in topology.order:
        st: dict[str, Any] = dict(topology.ends.get(d.name, {}))
        for p in d.spec.params:
            if p.numeric or p.type == "port":
                continue
            st[p.name] = struct_value(names, d.spec, p, d.args.get(p.name), report)
        struct[d.name] = MappingProxyType(st)
        if d.spec.varargs is not None:
            resolve = _VARARGS.get(d.spec.varargs.type)
            if resolve is not None:
                extra[d.name] = MappingProxyType(resolve(names, d, report))
    return struct, extra


def _spaces(names: Names, d: Declaration, report: Report) -> Mapping[str, Any]:
    """The spaces a list of varargs names (a gouy detector's)."""
    spaces = []
    for arg in d.varargs:
        e = arg.value
        sd = names.get(e.name) if isinstance(e, Name) else None
        if sd is None or not is_space(sd.spec):
            report.error(
                f"'{expr_text(e)}' is not a space",
                e.pos,
                report.suggest(
                    expr_text(e), lambda: [k for k, v in names.decls.items() if is_space(v.spec)]
                ),
            )
        else:
            spaces.append(sd.name)
    return {"spaces": tuple(spaces)}


def _dof_drives(names: Names, d: Declaration, report: Report) -> Mapping[str, Any]:
    """A degree of freedom's (parameter slot key, amplitude) pairs: each parameter a
    numeric parameter reference, each amplitude a constant real expression."""
    from modesim.model.expressions import EvalError, evaluate

    items = d.varargs
    if not items or len(items) % 2:
        report.error(
            f"{d.spec.name} '{d.name}' needs pairs PARAMETER AMPLITUDE, got {len(items)} value(s)",
            items[-1].value.pos if items else d.pos,
            f"e.g. dof {d.name} ETM.phi 1",
        )
        return {"drives": ()}
    drives = []
    for target, amp in zip(items[::2], items[1::2], strict=True):
        key = None
        if isinstance(target.value, Name):
            key = ref_key(names, target.value, report)
        else:
            report.error(
                f"'{expr_text(target.value)}' is not a parameter reference",
                target.value.pos,
                "a degree of freedom drives parameters such as ETM.phi or gin.w0",
            )

        def constant(nm: Name) -> Any:
            raise EvalError(
                f"a degree of freedom's amplitude must be a constant, not '{nm.name}'", nm.pos
            )

        try:
            value = evaluate(amp.value, constant)
        except EvalError as exc:
            diag = exc.diagnostic
            report.error(diag.message, diag.pos, diag.suggestion)
            continue
        if isinstance(value, bool) or not isinstance(value, int | float) or value == 0:
            report.error(
                f"amplitude '{expr_text(amp.value)}' must be a non-zero real number",
                amp.value.pos,
            )
            continue
        if key is not None:
            head = key.split(".")[0]
            sd = names.get(head)
            if key.endswith(".value") and sd is not None and sd.spec.category == "variable":
                key = head
            drives.append((key, float(value), target.value.pos))
    return {"drives": tuple(drives)}


#: What the varargs of a parameter type resolve to (link()'s items are topology).
_VARARGS: Mapping[str, Callable[[Names, Declaration, Report], Mapping[str, Any]]] = {
    "space": _spaces,
    "dof_item": _dof_drives,
}


def struct_value(
    names: Names, owner: ElementSpec, p: ParamSpec, arg: Arg | None, report: Report
) -> Any:
    """The value of the non-numeric parameter ``p`` of an element or command declared
    by ``owner``, from ``arg`` (its default when not given)."""
    if arg is None:
        return None if p.required else p.default
    e = arg.value
    t = p.type
    if t == "enum":
        return _enum(p, e, report)
    if t == "bool":
        v = _literal(e)
        if isinstance(v, bool):
            return v
        if isinstance(v, int) and v in (0, 1):
            return bool(v)
        report.error(f"'{p.name}' must be true or false, got '{expr_text(e)}'", e.pos)
        return p.default
    if t == "str":
        if isinstance(e, String):
            return e.value
        if isinstance(e, Name):
            return None if e.name in ("none", "None") else e.name
        report.error(f"'{p.name}' must be a string, got '{expr_text(e)}'", e.pos, 'quote it: "..."')
        return p.default
    if t == "node":
        return node_ref(names, p, e, report, port_reads_input=owner.category == "detector")
    if t == "output_node":
        # A port names its output node here (mmd's node2, as FINESSE 3 reads it).
        node = node_ref(names, p, e, report, port_reads_input=True)
        written_as_port = isinstance(e, Name) and not e.name.endswith((".i", ".o"))
        return f"{node[:-2]}.o" if node is not None and written_as_port else node
    if t == "detector_expr":
        return detector_expression(e)
    if t == "port_or_node":
        return cavity_source(names, e, report)
    if t == "element":
        return element_ref(names, p, e, report)
    if t == "param_ref":
        return param_ref(names, e, report)
    return None


def _literal(e: Expr) -> Any:
    if isinstance(e, Name) and e.name in CONSTANTS:
        return CONSTANTS[e.name]
    if isinstance(e, Number):
        return e.value
    return NOTHING


def _enum(p: ParamSpec, e: Expr, report: Report) -> Any:
    if isinstance(e, Name | String):
        word = e.name if isinstance(e, Name) else e.value
        if word in ("none", "None") and p.default is None:
            return None
        if word in p.allowed:
            return word
        lowered = word.casefold()
        if lowered in p.allowed:
            return lowered
        suggestion = did_you_mean(word, list(p.allowed))
        report.error(
            f"'{word}' is not a valid {p.name}",
            e.pos,
            (suggestion or "")
            + (" " if suggestion else "")
            + "expected one of: "
            + ", ".join(p.allowed),
        )
        return p.default
    report.error(f"'{p.name}' must be one of: {', '.join(p.allowed)}; got '{expr_text(e)}'", e.pos)
    return p.default


def element_ref(names: Names, p: ParamSpec, e: Expr, report: Report) -> str | None:
    """The name of an element of one of the kinds ``p.allowed`` declares."""
    if not isinstance(e, Name) or "." in e.name:
        report.error(f"'{p.name}' must be the name of a {'/'.join(p.allowed)}", e.pos)
        return None
    d = names.get(e.name)
    if d is None or (p.allowed and d.spec.name not in p.allowed):
        kinds = "/".join(p.allowed)
        what = f"a {d.spec.name}" if d is not None else "not defined"
        report.error(
            f"'{e.name}' is {what}; {p.name} must name a {kinds}",
            e.pos,
            report.suggest(
                e.name, lambda: [k for k, v in names.decls.items() if v.spec.name in p.allowed]
            ),
        )
        return None
    return e.name


def param_ref(names: Names, e: Expr, report: Report) -> str | None:
    """A sweep target: 'elem.param' as a slot key, a var by its name."""
    if not isinstance(e, Name):
        report.error(
            f"sweep target must be a parameter such as m1.phi, got '{expr_text(e)}'", e.pos
        )
        return None
    key = ref_key(names, e, report)
    if key is None:
        return None
    head = key.split(".")[0]
    d = names.get(head)
    if key.endswith(".value") and d is not None and d.spec.category == "variable":
        return head
    return key
