"""Pass 2 of the build: ports, nodes, spaces and links.

Topology follows FINESSE 3, in file order: ``space`` statements and ``link(...)``
commands join ports (unknown component or port, a port connected twice), ``link()``
making a space named ``<A>_<portA>__<B>_<portB>`` between consecutive components.

Every reference to a port or a node (``m1.p1``, ``m1.p1.o``) of the layout goes through
one resolver, :func:`locate`: it finds the component (a space has no ports of its own)
and checks the port; the callers (:func:`space_end`, :func:`node_ref`,
:func:`cavity_source`) check what may follow the port. ``link()``, whose items may also
be lengths, looks its components up in the same table (:meth:`Names.component`)
without reporting a name that is not one.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from modesim.components import COMPONENT_TYPES, component_type
from modesim.components.space import TYPE as SPACE_TYPE
from modesim.elements.spec import ElementSpec, ParamSpec
from modesim.errors import SourcePos, did_you_mean
from modesim.language.syntax import Arg, Expr, Name, expr_text
from modesim.model.binding import CommandUse, Declaration, Declared
from modesim.model.core import Link
from modesim.model.diagnostics import Report
from modesim.model.values import port_hint

__all__ = [
    "Names",
    "Topology",
    "cavity_source",
    "connect",
    "is_space",
    "locate",
    "node_ref",
    "space_end",
]


#: The kinds whose type is a space (asked once, here).
_SPACE_KINDS = frozenset(t.name for t in COMPONENT_TYPES if t.is_space)


def is_space(spec: ElementSpec) -> bool:
    """Whether ``spec`` declares a space (it joins other components' ports)."""
    return spec.name in _SPACE_KINDS and spec.category == "component"


@dataclass(frozen=True)
class Names:
    """Every declaration of the layout by name (``decls``, the spaces made by
    ``link()`` included) and the components with ports among them."""

    decls: Mapping[str, Declaration]
    components: Mapping[str, Declaration]

    @classmethod
    def of(cls, decls: Mapping[str, Declaration]) -> Names:
        return cls(
            decls,
            MappingProxyType(
                {
                    k: d
                    for k, d in decls.items()
                    if d.spec.category == "component" and not is_space(d.spec)
                }
            ),
        )

    def get(self, name: str) -> Declaration | None:
        return self.decls.get(name)

    def __contains__(self, name: str) -> bool:
        return name in self.decls

    def component(self, name: str) -> Declaration | None:
        """The component ``name`` if it has ports (is not a space), else None."""
        return self.components.get(name)

    def of_category(self, category: str) -> list[str]:
        return [k for k, v in self.decls.items() if v.spec.category == category]


# ========================================================= the one port resolver
def locate(
    names: Names, e: Name, report: Report, *, nodes: bool, check_port: bool = True
) -> tuple[Declaration, tuple[str, ...]] | None:
    """The component that ``e`` ('comp', 'comp.port', 'comp.port.dir', ...) names and
    the parts after it; None (reported) when there is no such component, or (with
    ``check_port``) no such port. ``nodes`` words the messages for a node reference (a
    space is not a component with nodes), else for a port reference."""
    head, *more = e.name.split(".")
    comp = names.components.get(head)
    if comp is None:
        _no_component(names, head, e, report, nodes)
        return None
    rest = tuple(more)
    if check_port and rest and rest[0] not in comp.spec.ports:
        no_port(comp, rest[0], e.pos, report)
        return None
    return comp, rest


def no_port(comp: Declaration, port: str, pos: SourcePos, report: Report) -> None:
    """Report that ``comp`` has no port ``port``."""
    ports = comp.spec.ports
    report.error(
        f"{comp.spec.name} '{comp.name}' has no port '{port}'",
        pos,
        did_you_mean(port, list(ports)) or port_hint(ports),
    )


def _no_component(names: Names, head: str, e: Name, report: Report, nodes: bool) -> None:
    d = names.get(head)
    if nodes:
        if d is not None and is_space(d.spec):
            report.error(
                f"'{head}' is a space: spaces have no nodes of their own",
                e.pos,
                "use a node of a component it connects",
            )
        elif d is not None:
            report.error(f"'{head}' is a {d.spec.name}, not an optical component", e.pos)
        else:
            report.error(
                f"node '{e.name}' does not exist: no component '{head}'",
                e.pos,
                report.suggest(head, lambda: names.components),
            )
    elif d is not None:
        report.error(f"'{head}' is a {d.spec.name}, not an optical component with ports", e.pos)
    else:
        report.error(
            f"unknown component '{head}'",
            e.pos,
            report.suggest(head, lambda: names.of_category("component")),
        )


# ===================================================== what may follow the port
def space_end(names: Names, e: Expr, what: str, report: Report) -> tuple[str, str] | None:
    """A space's end ``what`` (portA, portB): 'comp.port' -> (comp, port)."""
    if not isinstance(e, Name):
        report.error(f"{what} must be a port such as m1.p1, got '{expr_text(e)}'", e.pos)
        return None
    found = locate(names, e, report, nodes=False)
    if found is None:
        return None
    comp, rest = found
    if not rest:
        report.error(
            f"{what} must be a port of '{comp.name}', not the component itself",
            e.pos,
            f"e.g. {comp.name}.{comp.spec.ports[0]}" if comp.spec.ports else None,
        )
        return None
    if len(rest) > 1:
        report.error(
            f"{what} must be a port (comp.port), got the node '{e.name}'",
            e.pos,
            f"did you mean '{comp.name}.{rest[0]}'?",
        )
        return None
    return comp.name, rest[0]


def node_ref(
    names: Names, p: ParamSpec, e: Expr, report: Report, *, port_reads_input: bool
) -> str | None:
    """A full node name for parameter ``p``; with ``port_reads_input`` (a detector) a
    port names its input node, as in FINESSE 3."""
    if isinstance(e, Name) and e.name in ("none", "None") and p.default is None:
        return None
    if not isinstance(e, Name):
        report.error(f"'{p.name}' must be a node such as m1.p1.o, got '{expr_text(e)}'", e.pos)
        return None
    found = locate(names, e, report, nodes=True)
    if found is None:
        return None
    comp, rest = found
    if not rest:
        report.error(
            f"'{p.name}' must be a node, not the component '{comp.name}'",
            e.pos,
            f"e.g. {comp.name}.{comp.spec.ports[0]}.o",
        )
        return None
    port = rest[0]
    if len(rest) == 1:
        if port_reads_input:
            return f"{comp.name}.{port}.i"
        report.error(
            f"'{p.name}' must be a node, got the port '{e.name}'",
            e.pos,
            f"add the direction: '{e.name}.o' (leaving the component) or '{e.name}.i'",
        )
        return None
    if len(rest) > 2 or rest[1] not in ("i", "o"):
        report.error(
            f"'{e.name}' is not a node: the direction must be 'i' or 'o'",
            e.pos,
            f"'{comp.name}.{port}.o' (leaving) or '{comp.name}.{port}.i' (arriving)",
        )
        return None
    return e.name


def cavity_source(names: Names, e: Expr, report: Report) -> str | None:
    """A cavity's start: a port or output node of a component where a round trip can
    start (its type closes one there), as the output node 'comp.port.o'."""
    if not isinstance(e, Name):
        report.error(f"cavity source must be a node such as m1.p2.o, got '{expr_text(e)}'", e.pos)
        return None
    found = locate(names, e, report, nodes=True, check_port=False)
    if found is None:
        return None
    comp, rest = found
    if not rest or rest[0] not in comp.spec.ports:
        report.error(
            f"cavity source must be a port or output node of '{comp.name}'",
            e.pos,
            did_you_mean(rest[0], list(comp.spec.ports))
            if rest
            else f"e.g. {comp.name}.{comp.spec.ports[-1]}.o",
        )
        return None
    port = rest[0]
    if len(rest) == 2 and rest[1] != "o":
        report.error(
            f"cavity source must be an output node, got '{e.name}'",
            e.pos,
            f"use '{comp.name}.{port}.o'",
        )
        return None
    if len(rest) > 2:
        report.error(f"'{e.name}' is not a node", e.pos)
        return None
    if component_type(comp.spec.name).closes_round_trip(port) is None:
        report.error(
            f"a cavity must start at a mirror or beamsplitter, not the {comp.spec.name} "
            f"'{comp.name}'",
            e.pos,
        )
        return None
    return f"{comp.name}.{port}.o"


# ================================================================ pass 2: connect
@dataclass(frozen=True)
class Topology:
    """The result of pass 2: ``names`` with the spaces ``link()`` made, the links in
    file order, each space's ends as 'comp.port' (its portA/portB values) and every
    declaration in file order, a link()-made space where its link() stands."""

    names: Names
    links: tuple[Link, ...]
    ends: Mapping[str, Mapping[str, str]]
    order: tuple[Declaration, ...]


def connect(declared: Declared, report: Report) -> Topology:
    """Join the ports as the layout's spaces and ``link()`` commands say (pass 2)."""
    return _Connector(declared, report).run()


class _Connector:
    """The state of pass 2 while it walks the statements: which port is taken by
    which space (a port takes one), and the spaces made so far."""

    def __init__(self, declared: Declared, report: Report):
        self.declared = declared
        self.report = report
        self.decls: dict[str, Declaration] = dict(declared.decls)
        # The link()-made spaces join self.decls as they are made (a space has no ports).
        self.names = Names.of(self.decls)
        self.owner: dict[tuple[str, str], tuple[str, SourcePos | None]] = {}
        self.links: list[Link] = []
        self.ends: dict[str, Mapping[str, str]] = {}
        self.made: dict[CommandUse, list[Declaration]] = {}

    def run(self) -> Topology:
        for item in self.declared.sequence:
            if isinstance(item, Declaration) and is_space(item.spec):
                self._space(item)
            elif isinstance(item, CommandUse) and item.spec.name == "link":
                self._link(item)
        order: list[Declaration] = []
        for item in self.declared.sequence:
            if isinstance(item, Declaration):
                order.append(item)
            else:
                order.extend(self.made.get(item, ()))
        return Topology(
            Names(MappingProxyType(self.decls), self.names.components),
            tuple(self.links),
            MappingProxyType(self.ends),
            tuple(order),
        )

    def _claim(self, comp: str, port: str, space: str, pos: SourcePos | None) -> bool:
        taken = self.owner.get((comp, port))
        if taken is not None:
            other, opos = taken
            where = f" at line {opos.line}" if opos else ""
            self.report.error(
                f"port {comp}.{port} is already connected (by space '{other}'{where})",
                pos,
                "each port takes one space; use another port or a beamsplitter",
            )
            return False
        self.owner[(comp, port)] = (space, pos)
        return True

    def _join(
        self, name: str, a: tuple[str, str], b: tuple[str, str], pa: SourcePos, pb: SourcePos
    ) -> bool:
        ok_a = self._claim(*a, name, pa)
        ok_b = self._claim(*b, name, pb)
        if ok_a and ok_b:
            self.links.append(Link(name, a, b))
        return ok_a and ok_b

    def _space(self, decl: Declaration) -> None:
        a_arg, b_arg = decl.args.get("portA"), decl.args.get("portB")
        if a_arg is None or b_arg is None:
            return  # missing required parameter already reported
        a = space_end(self.names, a_arg.value, "portA", self.report)
        b = space_end(self.names, b_arg.value, "portB", self.report)
        if a is None or b is None:
            return
        if a == b:
            self.report.error(
                f"space '{decl.name}' connects port {a[0]}.{a[1]} to itself", b_arg.pos
            )
            return
        self._join(decl.name, a, b, a_arg.pos, b_arg.pos)
        self.ends[decl.name] = MappingProxyType(
            {"portA": f"{a[0]}.{a[1]}", "portB": f"{b[0]}.{b[1]}"}
        )

    def _link_items(self, cmd: CommandUse) -> list[tuple[str, str | None, str | None, Arg]]:
        """Each item of ``link()`` as ('comp' | 'port' | 'len' | 'bad', comp, port, arg)."""
        items: list[tuple[str, str | None, str | None, Arg]] = []
        for arg in cmd.varargs:
            e = arg.value
            if isinstance(e, Name):
                parts = e.name.split(".")
                comp = self.names.component(parts[0])
                if comp is not None:
                    if len(parts) == 1:
                        items.append(("comp", comp.name, None, arg))
                        continue
                    port = parts[1]
                    if port not in comp.spec.ports or len(parts) > 3:
                        no_port(comp, port, e.pos, self.report)
                        items.append(("bad", None, None, arg))
                        continue
                    items.append(("port", comp.name, port, arg))
                    continue
                d = self.names.get(parts[0])
                if d is not None and d.spec.category != "variable":
                    self.report.error(
                        f"cannot link '{e.name}': '{parts[0]}' is a {d.spec.name}, not an "
                        "optical component",
                        e.pos,
                    )
                    items.append(("bad", None, None, arg))
                    continue
            items.append(("len", None, None, arg))
        return items

    def _link(self, cmd: CommandUse) -> None:
        prev: tuple[str, str | None, Arg] | None = None
        between: list[Arg] = []
        for kind, comp, port, arg in self._link_items(cmd):
            if kind == "len":
                between.append(arg)
                continue
            if kind == "bad" or comp is None:
                prev, between = None, []
                continue
            if prev is None:
                if between:
                    self.report.error(
                        "a length in link() must stand between two components",
                        between[0].pos,
                        "move it between the components it separates",
                    )
                prev, between = (comp, port, arg), []
                continue
            if len(between) > 1:
                self.report.error(
                    "only one length may stand between two components in link()",
                    between[1].pos,
                    "add them up into one expression",
                )
            length = between[0] if between else None
            if prev[0] != comp:
                # Two items of the same component (BS.p1, BS.p3: through the
                # beamsplitter) are not joined, as in FINESSE 3.
                self._auto_space(cmd, prev, (comp, port, arg), length)
            prev, between = (comp, port, arg), []
        if between:
            self.report.error(
                "a length in link() must stand between two components",
                between[0].pos,
                "add the component that follows it",
            )

    def _pick_port(self, comp: str, port: str | None, arg: Arg) -> str | None:
        """The port given, or the component's only port, or its first free one."""
        if port is not None:
            return port
        ports = self.decls[comp].spec.ports
        if len(ports) == 1:
            return ports[0]
        for p in ports:
            if (comp, p) not in self.owner:
                return p
        self.report.error(
            f"no unconnected port left at '{comp}'",
            arg.pos,
            f"name the port explicitly ({', '.join(f'{comp}.{p}' for p in ports)})",
        )
        return None

    def _auto_space(
        self,
        cmd: CommandUse,
        a: tuple[str, str | None, Arg],
        b: tuple[str, str | None, Arg],
        length: Arg | None,
    ) -> None:
        pa = self._pick_port(*a)
        pb = self._pick_port(*b)
        if pa is None or pb is None:
            return
        if (a[0], pa) == (b[0], pb):
            self.report.error(f"link() connects port {a[0]}.{pa} to itself", b[2].pos)
            return
        name = f"{a[0]}_{pa}__{b[0]}_{pb}"
        if name in self.decls:
            self.report.error(
                f"link() would create space '{name}', but that name is taken",
                b[2].pos,
                "rename the element that uses it",
            )
            return
        if not self._join(name, (a[0], pa), (b[0], pb), a[2].pos, b[2].pos):
            return
        args = MappingProxyType({"L": length} if length is not None else {})
        decl = Declaration(name, SPACE_TYPE.spec, args, (), cmd.stmt.name_pos)
        self.decls[name] = decl
        self.made.setdefault(cmd, []).append(decl)
        self.ends[name] = MappingProxyType({"portA": f"{a[0]}.{pa}", "portB": f"{b[0]}.{pb}"})
