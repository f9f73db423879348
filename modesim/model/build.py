"""Syntax tree -> validated, fully evaluated :class:`~modesim.model.core.Model`.

:func:`build_model` works in passes, collecting *every* problem before raising
one :class:`~modesim.errors.ModesimError`:

1. declarations: element kinds and command names looked up in the registry
   (did-you-mean on a miss), duplicate and reserved names, arguments bound to
   parameters (positional order, keywords, aliases, missing required ones);
2. topology, in file order as FINESSE 3: ``space`` statements and ``link(...)``
   commands join ports (unknown component or port, a port connected twice);
3. parameter slots: every numeric parameter of every element is a slot
   ``elem.param`` (``x.value`` for a var, ``lambda0`` for the wavelength) holding
   an expression, a default or a rule derived from other slots (a mirror's
   missing R/T/L, Rcx/Rcy from Rc); references are resolved and the slots sorted
   in dependency order, cycles reported by name;
4. evaluation (modesim's evaluator, never Python eval) and assembly: types,
   units and ranges checked, R + T + L = 1, gauss q computed, detector nodes
   checked, commands (modes, tem, axes, trace_config) interpreted.

The slots and the assembled structure are kept in ``Model.program`` so that
:func:`apply_overrides` re-evaluates only what depends on the overridden values
and re-assembles the model.
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

from modesim.components.space import TYPE as SPACE_TYPE
from modesim.constants import DEFAULT_LAMBDA0
from modesim.elements.commands import ANALYSES
from modesim.elements.registry import (
    COMMAND_TABLE,
    ELEMENTS,
    FINESSE_UNSUPPORTED,
    command_spec,
    element_spec,
)
from modesim.elements.spec import DOMAINS, ElementSpec, ParamSpec
from modesim.errors import Diagnostic, ModesimError, SourcePos, did_you_mean
from modesim.language._gc import gc_paused
from modesim.language.syntax import (
    Arg,
    Array,
    CommandStmt,
    ElementStmt,
    Expr,
    Name,
    Number,
    Script,
    String,
    expr_text,
)
from modesim.model.core import (
    Analysis,
    CavitySource,
    Component,
    Detector,
    GaussSource,
    Link,
    Model,
    ModeSelection,
    SweepAxis,
    TemSpec,
    frozen_map,
    unknown_parameter,
)
from modesim.model.expressions import (
    CONSTANTS,
    FUNCTIONS,
    EvalError,
    dependency_order,
    evaluate,
    references,
)

#: Default reference wavelength (m), as FINESSE 3.
#: Largest accepted maxtem: beyond this the mode basis (and the run time) is absurd.
MAX_MAXTEM = 100
#: Tolerance on R + T + L = 1 (relative, as FINESSE 3's math.isclose) and on the
#: [0, 1] range (absolute, FINESSE 3's clip_with_tolerance).
RTL_SUM_RTOL = 1e-9
RTL_CLIP_TOL = 1e-12

RESERVED_NAMES = frozenset(CONSTANTS) | {"lambda0"}

#: Detectors whose ``Detector.node`` is their single ``node`` parameter.
_SINGLE_NODE_DETECTORS = frozenset({"pd", "pd1", "pd2", "ad", "fd", "bp", "qpd", "bpd"})

_GAUSS_FORMS = (
    frozenset({"w0", "z"}),
    frozenset({"zr", "z"}),
    frozenset({"w", "Rc"}),
    frozenset({"w", "S"}),
    frozenset({"q"}),
)

SPACE = SPACE_TYPE.spec
_GAUSS_BASES = ("w0", "z", "zr", "w", "Rc", "S", "q")


# ============================================================== program (handle)
@dataclass(frozen=True)
class Slot:
    """One numeric parameter value: from an expression (``expr``, with ``refs``
    mapping each referenced name to a slot key), a rule of other slots
    (``rule``) or a constant (``const``)."""

    key: str
    owner: str
    param: ParamSpec | None
    expr: Expr | None = None
    const: Any = None
    rule: Callable[[Mapping[str, Any]], Any] | None = None
    deps: tuple[str, ...] = ()
    refs: Mapping[str, str] = field(default_factory=frozen_map)
    pos: SourcePos | None = None


@dataclass(frozen=True)
class _Entry:
    """A declared element after binding and structural resolution.

    ``args`` maps parameter name -> the Arg that gave it; ``struct`` holds the
    non-numeric parameter values (nodes, ports, enums, strings, booleans);
    ``extra`` holds varargs-derived values (gouy spaces)."""

    name: str
    spec: ElementSpec
    pos: SourcePos | None
    args: Mapping[str, Arg]
    struct: Mapping[str, Any]
    extra: Mapping[str, Any] = field(default_factory=frozen_map)


@dataclass(frozen=True)
class Program:
    """The handle kept in ``Model.program``: slots in dependency order, their
    values, the overrides applied so far, and the structural part of the model."""

    slots: Mapping[str, Slot]
    order: tuple[str, ...]
    dependents: Mapping[str, tuple[str, ...]]
    values: Mapping[str, Any]
    fixed: frozenset[str]
    entries: tuple[_Entry, ...]
    links: tuple[Link, ...]
    var_names: tuple[str, ...]
    commands: Mapping[str, Any]
    source_text: str
    source_file: str

    # ------------------------------------------------- ParameterProgram protocol
    def apply(self, model: Model, overrides: Mapping[str, Any]) -> Model:
        return apply_overrides(model, overrides)

    def value(self, model: Model, target: str) -> Any:
        return parameter_value(model, target)

    def unit(self, model: Model, target: str) -> str:
        return parameter_unit(model, target)

    def slot_key(self, target: str) -> str | None:
        """Normalise an override/sweep target ('ITM.Rc', 'x', '&x', 'x.value',
        'lambda0', aliases) to a slot key, or None."""
        t = target.lstrip("&")
        if t in self.slots:
            return t
        if t in self.var_names:
            return f"{t}.value"
        head, _, tail = t.partition(".")
        for e in self.entries:
            if e.name == head:
                p = e.spec.param(tail)
                if p is not None and f"{head}.{p.name}" in self.slots:
                    return f"{head}.{p.name}"
        return None


# ======================================================================= helpers
def _tname(v: Any) -> str:
    if v is None:
        return "none"
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, str):
        return f"the word '{v}'"
    if isinstance(v, tuple):
        return "an array"
    if isinstance(v, complex):
        return f"the complex number {v}"
    return f"the number {v}"


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.12g}"
    return str(v)


class _Bad(Exception):
    """A value failed a type or range check (message, hint)."""

    def __init__(self, message: str, hint: str | None = None):
        super().__init__(message)
        self.message = message
        self.hint = hint


def coerce_value(value: Any, p: ParamSpec) -> Any:
    """Convert an evaluated value to parameter ``p``'s type and check its range.

    real -> float (a complex with zero imaginary part is accepted), complex ->
    complex (float if the imaginary part is 0), int -> int (integral floats
    accepted), real_or_pair -> float or (float, float). ``None`` only where the
    default is None. Raises :class:`_Bad` with a message naming the unit.
    """
    if value is None:
        if p.default is None:
            return None
        raise _Bad(f"'{p.name}' cannot be none", f"give a number{_unit_hint(p)}")
    if p.type == "real_or_pair" and isinstance(value, tuple):
        if len(value) != 2:
            raise _Bad(
                f"'{p.name}' takes one number or a pair [x, y], got {len(value)} values",
                f"e.g. {p.name}=[2.5, 3.0]",
            )
        pair = tuple(_as_real(v, p) for v in value)
        for v in pair:
            _check_domain(v, p)
        return pair
    if p.type in ("real", "real_or_pair"):
        v = _as_real(value, p)
    elif p.type == "complex":
        v = _as_number(value, p)
        if isinstance(v, complex) and v.imag == 0:
            v = v.real
        v = v if isinstance(v, complex) else float(v)
    elif p.type == "int":
        v = _as_real(value, p)
        if not math.isfinite(v) or v != int(v):
            raise _Bad(f"'{p.name}' must be an integer, got {_fmt(v)}")
        v = int(v)
    else:  # pragma: no cover - only numeric parameters are slots
        raise TypeError(p.type)
    _check_domain(v, p)
    return v


def _unit_hint(p: ParamSpec) -> str:
    return f" in {p.unit}" if p.unit else ""


def _as_number(value: Any, p: ParamSpec) -> int | float | complex:
    if isinstance(value, bool) or not isinstance(value, int | float | complex):
        raise _Bad(
            f"'{p.name}' must be a number{_unit_hint(p)}, got {_tname(value)}",
            "an element or node name is not a number; reference a parameter as elem.param",
        )
    return value


def _as_real(value: Any, p: ParamSpec) -> float:
    v = _as_number(value, p)
    if isinstance(v, complex):
        if v.imag != 0:
            raise _Bad(
                f"'{p.name}' must be real{_unit_hint(p)}, got the complex number {v}",
                "take real(...) or abs(...) of a complex expression",
            )
        v = v.real
    if math.isnan(v):
        raise _Bad(f"'{p.name}' is not a number (nan)")
    return float(v)


_DOMAIN_CHECKS: Mapping[str, Callable[[Any], bool]] = {
    "positive": lambda x: x > 0,
    "nonnegative": lambda x: x >= 0,
    "nonzero": lambda x: x != 0,
    "unit": lambda x: -RTL_CLIP_TOL <= x <= 1 + RTL_CLIP_TOL,
    "atleast1": lambda x: x >= 1,
}


def _check_domain(v: Any, p: ParamSpec) -> None:
    d = p.domain
    if d is None or v is None:
        return
    if not _DOMAIN_CHECKS[d](v):
        unit = f" {p.unit}" if p.unit and p.unit != "deg" else ""
        raise _Bad(f"'{p.name}' = {_fmt(v)}{unit} must be {DOMAINS[d]}{unit}")


def _describe(spec: ElementSpec, name: str | None) -> str:
    if spec.category == "command":
        return f"{spec.name}()"
    return f"{spec.name} '{name}'"


def _port_hint(ports: tuple[str, ...]) -> str:
    return "ports: " + ", ".join(ports) if ports else "it has no ports"


# ======================================================================= builder
@dataclass(eq=False)
class _Decl:
    name: str
    spec: ElementSpec
    stmt: ElementStmt | None
    args: dict[str, Arg]
    varargs: list[Arg]
    pos: SourcePos | None


@dataclass(eq=False)
class _Cmd:
    spec: ElementSpec
    stmt: CommandStmt
    args: dict[str, Arg]
    varargs: list[Arg]


class _Builder:
    def __init__(self, script: Script, source: str, filename: str):
        self.script = script
        self.source = source
        self.filename = filename
        self.errors: list[Diagnostic] = []
        self.decls: dict[str, _Decl] = {}
        self.sequence: list[_Decl | _Cmd] = []
        self.commands: dict[str, _Cmd] = {}
        self.port_owner: dict[tuple[str, str], tuple[str, SourcePos | None]] = {}
        self.links: list[Link] = []
        self.struct: dict[str, dict[str, Any]] = {}
        self.extra: dict[str, dict[str, Any]] = {}
        self.slots: dict[str, Slot] = {}
        self.values: dict[str, Any] = {}
        self.auto_spaces: dict[int, list[_Decl]] = {}
        self._decls_cache: list[_Decl] | None = None

    def err(self, message: str, pos: SourcePos | None, hint: str | None = None) -> None:
        self.errors.append(Diagnostic(message, pos, hint))

    # ------------------------------------------------------------ pass 1: declare
    def declare(self) -> None:
        analysis_seen: _Cmd | None = None
        for stmt in self.script.statements:
            if isinstance(stmt, ElementStmt):
                self._declare_element(stmt)
                continue
            spec = command_spec(stmt.name)
            if spec is None:
                if element_spec(stmt.name) is not None:
                    self.err(
                        f"'{stmt.name}' is an element, not a command",
                        stmt.name_pos,
                        f"declare it as '{stmt.name} NAME args...'",
                    )
                elif stmt.name in FINESSE_UNSUPPORTED:
                    self.err(
                        f"'{stmt.name}' is a FINESSE 3 command that modesim does not support",
                        stmt.name_pos,
                        "modesim computes the steady-state carrier and RF sidebands; remove "
                        "the line (commands: " + ", ".join(COMMAND_TABLE) + ")",
                    )
                else:
                    self.err(
                        f"unknown command '{stmt.name}'",
                        stmt.name_pos,
                        did_you_mean(stmt.name, list(COMMAND_TABLE))
                        or "commands: " + ", ".join(COMMAND_TABLE),
                    )
                continue
            args, varargs = self._bind(spec, stmt.args, f"{spec.name}()", stmt.name_pos)
            cmd = _Cmd(spec, stmt, args, varargs)
            if spec.name in ANALYSES:
                if analysis_seen is not None:
                    first = analysis_seen.stmt.name_pos
                    self.err(
                        f"a second analysis '{spec.name}()'",
                        stmt.name_pos,
                        f"only one of xaxis/x2axis/x3axis/noxaxis is allowed; the first is "
                        f"'{analysis_seen.spec.name}()' at line {first.line}",
                    )
                    continue
                analysis_seen = cmd
            elif spec.singular and spec.name in self.commands:
                first = self.commands[spec.name].stmt.name_pos
                self.err(
                    f"'{spec.name}()' given twice",
                    stmt.name_pos,
                    f"keep one; the first is at line {first.line}",
                )
                continue
            if spec.singular:
                self.commands[spec.name] = cmd
            self.sequence.append(cmd)

    def _declare_element(self, stmt: ElementStmt) -> None:
        spec = element_spec(stmt.kind)
        if spec is None:
            if command_spec(stmt.kind) is not None:
                self.err(
                    f"'{stmt.kind}' is a command, not an element",
                    stmt.kind_pos,
                    f"write it as '{stmt.kind}(...)' with its arguments in parentheses",
                )
            elif stmt.kind in FINESSE_UNSUPPORTED:
                self.err(
                    f"'{stmt.kind}' is a FINESSE 3 element that modesim does not support",
                    stmt.kind_pos,
                    "modesim's elements: " + ", ".join(s.name for s in _unique(ELEMENTS)),
                )
            else:
                self.err(
                    f"unknown element '{stmt.kind}'",
                    stmt.kind_pos,
                    did_you_mean(stmt.kind, list(ELEMENTS))
                    or "elements: " + ", ".join(s.name for s in _unique(ELEMENTS)),
                )
            return
        name = stmt.name
        if "." in name:
            self.err(
                f"element name '{name}' contains '.'",
                stmt.name_pos,
                "names are letters, digits and '_'; '.' separates ports and parameters",
            )
            return
        if name in RESERVED_NAMES:
            self.err(f"'{name}' is a reserved name", stmt.name_pos, "choose another name")
            return
        if name in self.decls:
            first = self.decls[name]
            where = f" at line {first.pos.line}" if first.pos else ""
            self.err(
                f"duplicate name '{name}'",
                stmt.name_pos,
                f"'{name}' is already a {first.spec.name}{where}; names must be unique",
            )
            return
        args, varargs = self._bind(spec, stmt.args, _describe(spec, name), stmt.name_pos)
        decl = _Decl(name, spec, stmt, args, varargs, stmt.name_pos)
        self.decls[name] = decl
        self.sequence.append(decl)

    def _bind(
        self, spec: ElementSpec, args: tuple[Arg, ...], what: str, where: SourcePos
    ) -> tuple[dict[str, Arg], list[Arg]]:
        """Match arguments to parameters: positional in declaration order (skipping
        keyword-only ones, extra ones to varargs), then keywords (and aliases)."""
        positional = spec.positional
        bound: dict[str, Arg] = {}
        varargs: list[Arg] = []
        i = 0
        keyword_seen = False
        for arg in args:
            if arg.key is None:
                if keyword_seen:
                    self.err(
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
                    self.err(
                        f"too many positional arguments: {what} takes {n} ({names})",
                        arg.pos,
                        "remove it, or name it as key=value",
                    )
                continue
            keyword_seen = True
            p = spec.param(arg.key)
            if p is None:
                keys = [k for k in spec.keywords]
                self.err(
                    f"unknown parameter '{arg.key}' of {spec.name}",
                    arg.key_pos,
                    did_you_mean(arg.key, keys)
                    or (
                        f"{spec.name} takes: " + ", ".join(p.name for p in spec.params)
                        if spec.params
                        else f"{spec.name} takes no keyword arguments"
                    ),
                )
                continue
            if p.name in bound:
                self.err(
                    f"parameter '{p.name}' given twice",
                    arg.key_pos,
                    f"it is already set at column {bound[p.name].pos.column}",
                )
                continue
            bound[p.name] = arg
        for p in spec.params:
            if p.required and p.name not in bound:
                unit = f" ({p.unit})" if p.unit else ""
                self.err(
                    f"{what}: missing required parameter '{p.name}'",
                    where,
                    f"add {p.name}=...{unit}: {p.doc}" if p.doc else f"add {p.name}=...",
                )
        return bound, varargs

    # ---------------------------------------------------------- pass 2: topology
    def connect_all(self) -> None:
        for item in self.sequence:
            if isinstance(item, _Decl) and item.spec is SPACE:
                self._space(item)
            elif isinstance(item, _Cmd) and item.spec.name == "link":
                self._link(item)

    def _component(self, name: str) -> _Decl | None:
        d = self.decls.get(name)
        if d is not None and d.spec.category == "component" and d.spec is not SPACE:
            return d
        return None

    def _resolve_port(self, e: Expr, what: str) -> tuple[str, str] | None:
        """'comp.port' -> (comp, port), reporting what is wrong otherwise."""
        if not isinstance(e, Name):
            self.err(f"{what} must be a port such as m1.p1, got '{expr_text(e)}'", e.pos)
            return None
        parts = e.name.split(".")
        comp = self._component_ref(parts[0], e)
        if comp is None:
            return None
        if len(parts) == 1:
            self.err(
                f"{what} must be a port of '{parts[0]}', not the component itself",
                e.pos,
                f"e.g. {parts[0]}.{comp.spec.ports[0]}" if comp.spec.ports else None,
            )
            return None
        port = parts[1]
        if port not in comp.spec.ports:
            self.err(
                f"{comp.spec.name} '{comp.name}' has no port '{port}'",
                e.pos,
                did_you_mean(port, list(comp.spec.ports)) or _port_hint(comp.spec.ports),
            )
            return None
        if len(parts) > 2:
            self.err(
                f"{what} must be a port (comp.port), got the node '{e.name}'",
                e.pos,
                f"did you mean '{parts[0]}.{port}'?",
            )
            return None
        return comp.name, port

    def _component_ref(self, name: str, e: Expr) -> _Decl | None:
        comp = self._component(name)
        if comp is not None:
            return comp
        d = self.decls.get(name)
        if d is not None:
            self.err(f"'{name}' is a {d.spec.name}, not an optical component with ports", e.pos)
        else:
            names = [k for k, v in self.decls.items() if v.spec.category == "component"]
            self.err(
                f"unknown component '{name}'",
                e.pos,
                did_you_mean(name, names),
            )
        return None

    def _claim(self, comp: str, port: str, space: str, pos: SourcePos | None) -> bool:
        owner = self.port_owner.get((comp, port))
        if owner is not None:
            other, opos = owner
            where = f" at line {opos.line}" if opos else ""
            self.err(
                f"port {comp}.{port} is already connected (by space '{other}'{where})",
                pos,
                "each port takes one space; use another port or a beamsplitter",
            )
            return False
        self.port_owner[(comp, port)] = (space, pos)
        return True

    def _space(self, decl: _Decl) -> None:
        a_arg, b_arg = decl.args.get("portA"), decl.args.get("portB")
        if a_arg is None or b_arg is None:
            return  # missing required parameter already reported
        a = self._resolve_port(a_arg.value, "portA")
        b = self._resolve_port(b_arg.value, "portB")
        if a is None or b is None:
            return
        if a == b:
            self.err(f"space '{decl.name}' connects port {a[0]}.{a[1]} to itself", b_arg.pos)
            return
        ok_a = self._claim(*a, decl.name, a_arg.pos)
        ok_b = self._claim(*b, decl.name, b_arg.pos)
        if ok_a and ok_b:
            self.links.append(Link(decl.name, a, b))
        self.struct[decl.name] = {"portA": f"{a[0]}.{a[1]}", "portB": f"{b[0]}.{b[1]}"}

    def _link(self, cmd: _Cmd) -> None:
        items: list[tuple[str, str | None, str | None, Arg]] = []
        for arg in cmd.varargs:
            e = arg.value
            if isinstance(e, Name):
                parts = e.name.split(".")
                comp = self._component(parts[0])
                if comp is not None:
                    if len(parts) == 1:
                        items.append(("comp", comp.name, None, arg))
                        continue
                    port = parts[1]
                    if port not in comp.spec.ports or len(parts) > 3:
                        self.err(
                            f"{comp.spec.name} '{comp.name}' has no port '{port}'",
                            e.pos,
                            did_you_mean(port, list(comp.spec.ports))
                            or _port_hint(comp.spec.ports),
                        )
                        items.append(("bad", None, None, arg))
                        continue
                    items.append(("port", comp.name, port, arg))
                    continue
                d = self.decls.get(parts[0])
                if d is not None and d.spec.category != "variable":
                    self.err(
                        f"cannot link '{e.name}': '{parts[0]}' is a {d.spec.name}, not an "
                        "optical component",
                        e.pos,
                    )
                    items.append(("bad", None, None, arg))
                    continue
            items.append(("len", None, None, arg))
        prev = None
        between: list[Arg] = []
        for kind, comp, port, arg in items:
            if kind == "len":
                between.append(arg)
                continue
            if kind == "bad":
                prev, between = None, []
                continue
            if prev is None:
                if between:
                    self.err(
                        "a length in link() must stand between two components",
                        between[0].pos,
                        "move it between the components it separates",
                    )
                prev, between = (comp, port, arg), []
                continue
            if len(between) > 1:
                self.err(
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
            self.err(
                "a length in link() must stand between two components",
                between[0].pos,
                "add the component that follows it",
            )

    def _pick_port(self, comp: str, port: str | None, arg: Arg) -> str | None:
        if port is not None:
            return port
        ports = self.decls[comp].spec.ports
        if len(ports) == 1:
            return ports[0]
        for p in ports:
            if (comp, p) not in self.port_owner:
                return p
        self.err(
            f"no unconnected port left at '{comp}'",
            arg.pos,
            f"name the port explicitly ({', '.join(f'{comp}.{p}' for p in ports)})",
        )
        return None

    def _auto_space(self, cmd: _Cmd, a, b, length: Arg | None) -> None:
        pa = self._pick_port(a[0], a[1], a[2])
        pb = self._pick_port(b[0], b[1], b[2])
        if pa is None or pb is None:
            return
        if (a[0], pa) == (b[0], pb):
            self.err(f"link() connects port {a[0]}.{pa} to itself", b[2].pos)
            return
        name = f"{a[0]}_{pa}__{b[0]}_{pb}"
        if name in self.decls:
            self.err(
                f"link() would create space '{name}', but that name is taken",
                b[2].pos,
                "rename the element that uses it",
            )
            return
        ok_a = self._claim(a[0], pa, name, a[2].pos)
        ok_b = self._claim(b[0], pb, name, b[2].pos)
        if not (ok_a and ok_b):
            return
        args = {"L": length} if length is not None else {}
        decl = _Decl(name, SPACE, None, args, [], cmd.stmt.name_pos)
        self.decls[name] = decl
        # Declared where the link() stands (see _decl_list).
        self.auto_spaces.setdefault(id(cmd), []).append(decl)
        self.links.append(Link(name, (a[0], pa), (b[0], pb)))
        self.struct[name] = {"portA": f"{a[0]}.{pa}", "portB": f"{b[0]}.{pb}"}

    # -------------------------------------------------------------- pass 3: slots
    def make_slots(self) -> None:
        lam = self.commands.get("lambda")
        lam_arg = lam.args.get("value") if lam else None
        lam_spec = COMMAND_TABLE["lambda"].params[0]
        if lam_arg is None:
            self.slots["lambda0"] = Slot("lambda0", "", lam_spec, const=DEFAULT_LAMBDA0)
        else:
            self._add_slot("lambda0", "", lam_spec, lam_arg, DEFAULT_LAMBDA0)
        for d in self._decl_list():
            if d.spec.name in ("mirror", "beamsplitter"):
                self._surface_slots(d)
                continue
            for p in d.spec.params:
                if p.numeric:
                    self._add_slot(f"{d.name}.{p.name}", d.name, p, d.args.get(p.name), p.default)

    def _decl_list(self) -> list[_Decl]:
        """Declarations in file order, link()-made spaces at their link()."""
        if self._decls_cache is None:
            out: list[_Decl] = []
            for item in self.sequence:
                if isinstance(item, _Decl):
                    out.append(item)
                else:
                    out.extend(self.auto_spaces.get(id(item), ()))
            self._decls_cache = out
        return self._decls_cache

    def _add_slot(self, key: str, owner: str, p: ParamSpec, arg: Arg | None, default: Any) -> None:
        if arg is None:
            if p.required:
                # Missing required parameter (already reported): no value.
                self.slots[key] = Slot(key, owner, p, rule=_unresolved)
            else:
                self.slots[key] = Slot(key, owner, p, const=default)
            return
        refs: dict[str, str] = {}
        ok = True
        for nm in references(arg.value):
            if nm.name in refs:
                continue
            target = self._ref_key(nm, key)
            if target is None:
                ok = False
            else:
                refs[nm.name] = target
        self.slots[key] = Slot(
            key,
            owner,
            p,
            expr=arg.value if ok else None,
            const=None,
            deps=tuple(dict.fromkeys(refs.values())),
            refs=MappingProxyType(refs),
            pos=arg.value.pos,
        )
        if not ok:
            # Unresolvable reference (already reported): keep the slot out of evaluation.
            self.slots[key] = replace(self.slots[key], rule=_unresolved)

    def _surface_slots(self, d: _Decl) -> None:
        given = [k for k in ("R", "T", "L") if k in d.args]
        for p in d.spec.params:
            if p.name in ("R", "T", "L"):
                continue
            self._add_slot(f"{d.name}.{p.name}", d.name, p, d.args.get(p.name), p.default)
        specs = {p.name: p for p in d.spec.params}
        if not given:
            for k, v in (("R", 0.5), ("T", 0.5), ("L", 0.0)):
                self.slots[f"{d.name}.{k}"] = Slot(f"{d.name}.{k}", d.name, specs[k], const=v)
        elif len(given) == 1:
            self.err(
                f"{_describe(d.spec, d.name)}: give two of R, T and L (only {given[0]} given)",
                d.args[given[0]].key_pos or d.args[given[0]].pos,
                "e.g. R=0.99 T=0.01, or R=0.99 L=0 (the third is 1 minus the others)",
            )
            for k in ("R", "T", "L"):
                self._add_slot(f"{d.name}.{k}", d.name, specs[k], d.args.get(k), 0.0)
        else:
            for k in given:
                self._add_slot(f"{d.name}.{k}", d.name, specs[k], d.args[k], None)
            if len(given) == 2:
                (missing,) = [k for k in ("R", "T", "L") if k not in given]
                a, b = (f"{d.name}.{k}" for k in given)
                self.slots[f"{d.name}.{missing}"] = Slot(
                    f"{d.name}.{missing}",
                    d.name,
                    specs[missing],
                    rule=_one_minus(a, b),
                    deps=(a, b),
                )
        rc = f"{d.name}.Rc"
        for i, plane in enumerate(("Rcx", "Rcy")):
            p = ParamSpec(
                plane,
                "real",
                "m",
                math.inf,
                f"Radius of curvature ({plane[-1]}).",
                domain="nonzero",
            )
            self.slots[f"{d.name}.{plane}"] = Slot(
                f"{d.name}.{plane}", d.name, p, rule=_pick_plane(rc, i), deps=(rc,)
            )

    def _ref_key(self, nm: Name, where: str) -> str | None:
        """The slot a name in an expression refers to (reporting a bad one)."""
        parts = nm.name.split(".")
        head = parts[0]
        d = self.decls.get(head)
        if len(parts) == 1:
            if d is not None and d.spec.category == "variable":
                return f"{head}.value"
            if d is not None:
                example = next((p.name for p in d.spec.params if p.numeric), None)
                self.err(
                    f"'{head}' is a {d.spec.name}, not a number",
                    nm.pos,
                    f"reference one of its parameters, e.g. {head}.{example}" if example else None,
                )
                return None
            if head in FUNCTIONS:
                self.err(f"'{head}' is a function, not a value", nm.pos, f"call it: {head}(...)")
                return None
            candidates = [k for k, v in self.decls.items() if v.spec.category == "variable"]
            candidates += [k for k in CONSTANTS if k.islower()]
            self.err(
                f"unknown name '{head}'",
                nm.pos,
                did_you_mean(head, candidates + list(self.decls))
                or f"define it with 'var {head} VALUE', or reference a parameter as elem.param",
            )
            return None
        if d is None:
            self.err(
                f"unknown element '{head}' in '{nm.name}'",
                nm.pos,
                did_you_mean(head, list(self.decls)),
            )
            return None
        if len(parts) > 2:
            if d.spec.category == "component" and parts[1] in d.spec.ports:
                self.err(f"'{nm.name}' is a node, not a number", nm.pos)
            else:
                self.err(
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
            self.err(f"'{nm.name}' is not a number (it is a {p.type})", nm.pos)
            return None
        if d.spec.category == "component" and pname in d.spec.ports:
            self.err(f"'{nm.name}' is a port, not a number", nm.pos)
            return None
        numeric = [q.name for q in d.spec.params if q.numeric] + list(d.spec.derived)
        self.err(
            f"{d.spec.name} '{head}' has no parameter '{pname}'",
            nm.pos,
            did_you_mean(pname, numeric)
            or ("parameters: " + ", ".join(numeric) if numeric else "it has no parameters"),
        )
        return None

    # --------------------------------------------------------- pass 4: evaluation
    def evaluate_slots(self) -> tuple[tuple[str, ...], Mapping[str, tuple[str, ...]]]:
        deps = {k: s.deps for k, s in self.slots.items()}
        order, cycles = dependency_order(deps)
        for cycle in cycles:
            first = self.slots[cycle[0]]
            pos = first.pos
            nxt = cycle[1]
            # Point at the reference to the next member of the cycle.
            for nm in references(first.expr) if first.expr is not None else ():
                if first.refs.get(nm.name) == nxt:
                    pos = nm.pos
                    break
            self.err(
                "dependency cycle: " + " -> ".join(cycle),
                pos,
                "give one of these parameters a value that does not depend on the others",
            )
        dependents: dict[str, list[str]] = {}
        for k, ds in deps.items():
            for dkey in ds:
                dependents.setdefault(dkey, []).append(k)
        for key in order:
            self._eval_slot(self.slots[key], self.values)
        return order, MappingProxyType({k: tuple(v) for k, v in dependents.items()})

    def _eval_slot(self, slot: Slot, values: dict[str, Any]) -> None:
        err = _eval_slot(slot, values)
        if err is not None:
            self.errors.append(err)

    # ------------------------------------------------------------ structural pass
    def resolve_structure(self) -> None:
        """Non-numeric parameters of every element: nodes, enums, strings, bools."""
        for d in self._decl_list():
            st = self.struct.setdefault(d.name, {})
            for p in d.spec.params:
                if p.numeric or p.type == "port":
                    continue
                arg = d.args.get(p.name)
                st[p.name] = self._struct_value(d, p, arg)
            if d.spec.varargs is not None and d.spec.varargs.type == "space":
                spaces = []
                for arg in d.varargs:
                    e = arg.value
                    sd = self.decls.get(e.name) if isinstance(e, Name) else None
                    if sd is None or sd.spec is not SPACE:
                        self.err(
                            f"'{expr_text(e)}' is not a space",
                            e.pos,
                            did_you_mean(
                                expr_text(e), [k for k, v in self.decls.items() if v.spec is SPACE]
                            ),
                        )
                    else:
                        spaces.append(sd.name)
                self.extra[d.name] = {"spaces": tuple(spaces)}

    def _struct_value(self, d: _Decl | _Cmd, p: ParamSpec, arg: Arg | None) -> Any:
        if arg is None:
            return None if p.required else p.default
        e = arg.value
        t = p.type
        if t == "enum":
            return self._enum(p, e)
        if t == "bool":
            v = self._literal(e)
            if isinstance(v, bool):
                return v
            if isinstance(v, int) and v in (0, 1):
                return bool(v)
            self.err(f"'{p.name}' must be true or false, got '{expr_text(e)}'", e.pos)
            return p.default
        if t == "str":
            if isinstance(e, String):
                return e.value
            if isinstance(e, Name):
                return None if e.name in ("none", "None") else e.name
            self.err(f"'{p.name}' must be a string, got '{expr_text(e)}'", e.pos, 'quote it: "..."')
            return p.default
        if t == "node":
            return self._node(d, p, e)
        if t == "port_or_node":
            return self._cavity_source(e)
        if t == "element":
            return self._element_ref(p, e)
        if t == "param_ref":
            return self._param_ref(e)
        return None

    def _literal(self, e: Expr) -> Any:
        if isinstance(e, Name) and e.name in CONSTANTS:
            return CONSTANTS[e.name]
        if isinstance(e, Number):
            return e.value
        return _NOTHING

    def _enum(self, p: ParamSpec, e: Expr) -> Any:
        if isinstance(e, Name | String):
            word = e.name if isinstance(e, Name) else e.value
            if word in ("none", "None") and p.default is None:
                return None
            if word in p.allowed:
                return word
            lowered = word.casefold()
            if lowered in p.allowed:
                return lowered
            self.err(
                f"'{word}' is not a valid {p.name}",
                e.pos,
                (did_you_mean(word, list(p.allowed)) or "")
                + (" " if did_you_mean(word, list(p.allowed)) else "")
                + "expected one of: "
                + ", ".join(p.allowed),
            )
            return p.default
        self.err(f"'{p.name}' must be one of: {', '.join(p.allowed)}; got '{expr_text(e)}'", e.pos)
        return p.default

    def _node(self, d: _Decl | _Cmd, p: ParamSpec, e: Expr) -> str | None:
        """A full node name; a detector given a port reads its input node (as
        FINESSE 3)."""
        if isinstance(e, Name) and e.name in ("none", "None") and p.default is None:
            return None
        if not isinstance(e, Name):
            self.err(f"'{p.name}' must be a node such as m1.p1.o, got '{expr_text(e)}'", e.pos)
            return None
        parts = e.name.split(".")
        comp = self._node_component(parts[0], e)
        if comp is None:
            return None
        if len(parts) == 1:
            self.err(
                f"'{p.name}' must be a node, not the component '{parts[0]}'",
                e.pos,
                f"e.g. {parts[0]}.{comp.spec.ports[0]}.o",
            )
            return None
        port = parts[1]
        if port not in comp.spec.ports:
            self.err(
                f"{comp.spec.name} '{comp.name}' has no port '{port}'",
                e.pos,
                did_you_mean(port, list(comp.spec.ports)) or _port_hint(comp.spec.ports),
            )
            return None
        if len(parts) == 2:
            spec = d.spec
            if spec.category == "detector":
                return f"{comp.name}.{port}.i"
            self.err(
                f"'{p.name}' must be a node, got the port '{e.name}'",
                e.pos,
                f"add the direction: '{e.name}.o' (leaving the component) or '{e.name}.i'",
            )
            return None
        if len(parts) > 3 or parts[2] not in ("i", "o"):
            self.err(
                f"'{e.name}' is not a node: the direction must be 'i' or 'o'",
                e.pos,
                f"'{comp.name}.{port}.o' (leaving) or '{comp.name}.{port}.i' (arriving)",
            )
            return None
        return e.name

    def _node_component(self, name: str, e: Expr) -> _Decl | None:
        comp = self._component(name)
        if comp is not None:
            return comp
        d = self.decls.get(name)
        if d is not None and d.spec is SPACE:
            self.err(
                f"'{name}' is a space: spaces have no nodes of their own",
                e.pos,
                "use a node of a component it connects",
            )
            return None
        if d is not None:
            self.err(f"'{name}' is a {d.spec.name}, not an optical component", e.pos)
            return None
        names = [
            k
            for k, v in self.decls.items()
            if v.spec.category == "component" and v.spec is not SPACE
        ]
        self.err(
            f"node '{e.name}' does not exist: no component '{name}'",
            e.pos,
            did_you_mean(name, names),
        )
        return None

    def _cavity_source(self, e: Expr) -> str | None:
        if not isinstance(e, Name):
            self.err(f"cavity source must be a node such as m1.p2.o, got '{expr_text(e)}'", e.pos)
            return None
        parts = e.name.split(".")
        comp = self._node_component(parts[0], e)
        if comp is None:
            return None
        if len(parts) < 2 or parts[1] not in comp.spec.ports:
            self.err(
                f"cavity source must be a port or output node of '{comp.name}'",
                e.pos,
                did_you_mean(parts[1], list(comp.spec.ports))
                if len(parts) > 1
                else f"e.g. {comp.name}.{comp.spec.ports[-1]}.o",
            )
            return None
        if len(parts) == 3 and parts[2] != "o":
            self.err(
                f"cavity source must be an output node, got '{e.name}'",
                e.pos,
                f"use '{parts[0]}.{parts[1]}.o'",
            )
            return None
        if len(parts) > 3:
            self.err(f"'{e.name}' is not a node", e.pos)
            return None
        if comp.spec.name not in ("mirror", "beamsplitter"):
            self.err(
                f"a cavity must start at a mirror or beamsplitter, not the {comp.spec.name} "
                f"'{comp.name}'",
                e.pos,
            )
            return None
        return f"{parts[0]}.{parts[1]}.o"

    def _element_ref(self, p: ParamSpec, e: Expr) -> str | None:
        if not isinstance(e, Name) or "." in e.name:
            self.err(f"'{p.name}' must be the name of a {'/'.join(p.allowed)}", e.pos)
            return None
        d = self.decls.get(e.name)
        if d is None or (p.allowed and d.spec.name not in p.allowed):
            kinds = "/".join(p.allowed)
            names = [k for k, v in self.decls.items() if v.spec.name in p.allowed]
            what = f"a {d.spec.name}" if d is not None else "not defined"
            self.err(
                f"'{e.name}' is {what}; {p.name} must name a {kinds}",
                e.pos,
                did_you_mean(e.name, names),
            )
            return None
        return e.name

    def _param_ref(self, e: Expr) -> str | None:
        if not isinstance(e, Name):
            self.err(
                f"sweep target must be a parameter such as m1.phi, got '{expr_text(e)}'", e.pos
            )
            return None
        key = self._ref_key(e, "sweep")
        if key is None:
            return None
        if key.endswith(".value") and self.decls[key.split(".")[0]].spec.category == "variable":
            return key.split(".")[0]
        return key

    # -------------------------------------------------------------- commands
    def interpret_commands(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "tem": [],
            "modes": ModeSelection(),
            "analysis": Analysis(),
            "symmetric": True,
        }
        for item in self.sequence:
            if not isinstance(item, _Cmd):
                continue
            name = item.spec.name
            if name == "modes":
                out["modes"] = self._modes(item)
            elif name == "tem":
                tem = self._tem(item)
                if tem is not None:
                    out["tem"].append(tem)
            elif name in ("xaxis", "x2axis", "x3axis"):
                out["analysis"] = self._axes(item)
            elif name == "noxaxis":
                out["analysis"] = Analysis("noxaxis")
            elif name == "trace_config":
                arg = item.args.get("symmetric")
                out["symmetric"] = self._struct_value(item, item.spec.params[0], arg)
        out["tem"] = tuple(out["tem"])
        return out

    def _cmd_number(self, cmd: _Cmd, p: ParamSpec) -> Any:
        """Evaluate a numeric command argument against the slot values."""
        arg = cmd.args.get(p.name)
        if arg is None:
            return None if p.required else p.default
        try:
            value = evaluate(arg.value, self._resolver(arg.value))
            return coerce_value(value, p)
        except EvalError as exc:
            self.errors.append(exc.diagnostic)
        except _Bad as bad:
            self.err(f"{cmd.spec.name}(): {bad.message}", arg.value.pos, bad.hint)
        except _Unresolved:
            pass
        return _NOTHING

    def _resolver(self, expr: Expr) -> Callable[[Name], Any]:
        refs = {}
        for nm in references(expr):
            if nm.name not in refs:
                refs[nm.name] = self._ref_key(nm, "command")

        def resolve(nm: Name) -> Any:
            key = refs.get(nm.name)
            if key is None or key not in self.values:
                raise _Unresolved()
            return self.values[key]

        return resolve

    def _modes(self, cmd: _Cmd) -> ModeSelection:
        params = {p.name: p for p in cmd.spec.params}
        maxtem = self._cmd_number(cmd, params["maxtem"])
        if maxtem is _NOTHING:
            return ModeSelection()
        if maxtem is not None and maxtem > MAX_MAXTEM:
            arg = cmd.args["maxtem"]
            self.err(
                f"maxtem = {maxtem} is absurdly large (the limit is {MAX_MAXTEM})",
                arg.value.pos,
                "the number of modes grows as maxtem^2/2; a few orders usually suffice",
            )
            return ModeSelection()
        marg = cmd.args.get("modes")
        include = self._mode_list(cmd, "include")
        remove = self._mode_list(cmd, "remove")
        if marg is None:
            if maxtem is None:
                if include or remove:
                    return ModeSelection("list", 0, ((0, 0),), include, remove)
                self.err(
                    "modes() needs maxtem=N or a mode selection",
                    cmd.stmt.name_pos,
                    "e.g. modes(maxtem=2), modes(even, 4) or modes(off)",
                )
                return ModeSelection()
            return ModeSelection("maxtem", maxtem, (), include, remove)
        e = marg.value
        if isinstance(e, Name | String):
            word = e.name if isinstance(e, Name) else e.value
            word = word.casefold()
            if word == "off":
                return ModeSelection("off", 0, (), include, remove)
            if word in ("even", "odd", "x", "y"):
                if maxtem is None:
                    self.err(
                        f"modes({word}) needs a maximum order",
                        e.pos,
                        f"e.g. modes({word}, 4) or modes({word}, maxtem=4)",
                    )
                    return ModeSelection()
                return ModeSelection(word, maxtem, (), include, remove)
            self.err(
                f"'{word}' is not a mode selection",
                e.pos,
                (did_you_mean(word, ["off", "even", "odd", "x", "y"]) or "")
                + " expected off, even, odd, x, y or a list [[n, m], ...]",
            )
            return ModeSelection()
        pairs = self._pairs(e, "modes")
        if pairs is None:
            return ModeSelection()
        return ModeSelection("list", 0, pairs, include, remove)

    def _mode_list(self, cmd: _Cmd, key: str) -> tuple[tuple[int, int], ...]:
        arg = cmd.args.get(key)
        if arg is None:
            return ()
        e = arg.value
        # A single pair [n, m] or 'nm' string, or a list of these.
        if isinstance(e, String) or (
            isinstance(e, Array) and e.items and not isinstance(e.items[0], Array | String)
        ):
            e = Array(e.pos, (e,))
        return self._pairs(e, key) or ()

    def _pairs(self, e: Expr, what: str) -> tuple[tuple[int, int], ...] | None:
        if not isinstance(e, Array):
            self.err(
                f"{what}: expected a list of mode indices [[n, m], ...], got '{expr_text(e)}'",
                e.pos,
            )
            return None
        out = []
        for item in e.items:
            pair = self._pair(item, what)
            if pair is None:
                return None
            out.append(pair)
        return tuple(out)

    def _pair(self, item: Expr, what: str) -> tuple[int, int] | None:
        if isinstance(item, String):
            s = item.value
            if len(s) == 2 and s.isdigit():
                return int(s[0]), int(s[1])
            self.err(
                f"{what}: '{s}' is not a mode index string like '11'",
                item.pos,
                "use [n, m] for orders above 9",
            )
            return None
        if isinstance(item, Array) and len(item.items) == 2:
            vals = []
            for sub in item.items:
                try:
                    v = evaluate(sub, self._resolver(sub))
                except (EvalError, _Unresolved):
                    v = None
                if isinstance(v, bool) or not isinstance(v, int | float) or v != int(v) or v < 0:
                    self.err(
                        f"{what}: mode indices must be integers >= 0, got '{expr_text(sub)}'",
                        sub.pos,
                    )
                    return None
                vals.append(int(v))
            return vals[0], vals[1]
        self.err(f"{what}: expected a mode index pair [n, m], got '{expr_text(item)}'", item.pos)
        return None

    def _tem(self, cmd: _Cmd) -> TemSpec | None:
        ps = {p.name: p for p in cmd.spec.params}
        laser_arg = cmd.args.get("laser")
        laser = self._element_ref(ps["laser"], laser_arg.value) if laser_arg else None
        vals = {k: self._cmd_number(cmd, ps[k]) for k in ("n", "m", "factor", "phase")}
        if laser is None or any(v is _NOTHING or v is None for v in vals.values()):
            return None
        return TemSpec(laser, vals["n"], vals["m"], vals["factor"], vals["phase"])

    def _axes(self, cmd: _Cmd) -> Analysis:
        n = {"xaxis": 1, "x2axis": 2, "x3axis": 3}[cmd.spec.name]
        ps = {p.name: p for p in cmd.spec.params}
        relative = self._struct_value(cmd, ps["relative"], cmd.args.get("relative"))
        axes = []
        for i in range(n):
            sfx = "" if n == 1 else str(i + 1)
            targ = cmd.args.get("parameter" + sfx)
            target = self._param_ref(targ.value) if targ else None
            scale = self._struct_value(cmd, ps["mode" + sfx], cmd.args.get("mode" + sfx))
            start = self._cmd_number(cmd, ps["start" + sfx])
            stop = self._cmd_number(cmd, ps["stop" + sfx])
            steps = self._cmd_number(cmd, ps["steps" + sfx])
            vals = (target, scale, start, stop, steps)
            if any(v is None or v is _NOTHING for v in vals):
                continue
            if scale == "log" and (start <= 0 or stop <= 0):
                self.err(
                    "a log axis needs start and stop > 0",
                    cmd.args["start" + sfx].value.pos,
                    "use lin, or positive limits",
                )
                continue
            axes.append(
                SweepAxis(target, scale, start, stop, steps, bool(relative), targ.value.pos)
            )
        if len(axes) != n:
            return Analysis()
        return Analysis(cmd.spec.name, tuple(axes))

    # ------------------------------------------------------------------- build
    def build(self) -> Model:
        self.declare()
        self.connect_all()
        self.make_slots()
        order, dependents = self.evaluate_slots()
        self.resolve_structure()
        commands = self.interpret_commands()
        entries = tuple(
            _Entry(
                d.name,
                d.spec,
                d.pos,
                MappingProxyType(dict(d.args)),
                MappingProxyType(self.struct.get(d.name, {})),
                MappingProxyType(self.extra.get(d.name, {})),
            )
            for d in self._decl_list()
        )
        program = Program(
            slots=MappingProxyType(self.slots),
            order=order,
            dependents=dependents,
            values=MappingProxyType(self.values),
            fixed=frozenset(),
            entries=entries,
            links=tuple(self.links),
            var_names=tuple(d.name for d in entries if d.spec.category == "variable"),
            commands=MappingProxyType(commands),
            source_text=self.source,
            source_file=self.filename,
        )
        if self.errors:
            # Assembly checks need every value; report what we have so far, plus any
            # assembly problems of the elements whose values are all known.
            assemble_errors = _assemble(program, partial=True)
            raise ModesimError(_sorted(self.errors + assemble_errors), self.source)
        return _assemble(program)


class _Unresolved(Exception):
    """A referenced value is unavailable (its problem is reported elsewhere)."""


_NOTHING: Any = object()


def _unresolved(values: Mapping[str, Any]) -> Any:
    raise _Unresolved()


def _one_minus(a: str, b: str) -> Callable[[Mapping[str, Any]], Any]:
    def rule(values: Mapping[str, Any]) -> Any:
        return 1 - (values[a] + values[b])

    return rule


def _pick_plane(rc_key: str, index: int) -> Callable[[Mapping[str, Any]], Any]:
    def rule(values: Mapping[str, Any]) -> Any:
        rc = values[rc_key]
        if isinstance(rc, tuple):
            if len(rc) != 2:
                raise _Unresolved()  # reported by the check of Rc itself
            return rc[index]
        return rc

    return rule


def _eval_slot(slot: Slot, values: dict[str, Any]) -> Diagnostic | None:
    """Evaluate one slot into ``values`` (skipped when a dependency is missing)."""
    if any(d not in values for d in slot.deps):
        return None
    try:
        if slot.rule is not None:
            values[slot.key] = slot.rule(values)
        elif slot.expr is not None:
            refs = slot.refs
            values[slot.key] = evaluate(slot.expr, lambda nm: values[refs[nm.name]])
        else:
            values[slot.key] = slot.const
    except EvalError as exc:
        return exc.diagnostic
    except _Unresolved:
        return None
    except TypeError:
        # Arithmetic on a value of the wrong type inside a derived rule (e.g. R given as
        # a pair): the type check of the given value reports it.
        return None
    return None


def _sorted(diags: list[Diagnostic]) -> list[Diagnostic]:
    def key(d: Diagnostic):
        p = d.pos
        return (0, p.line, p.column) if p is not None else (1, 0, 0)

    seen = set()
    out = []
    for d in sorted(diags, key=key):
        k = (d.message, d.pos)
        if k not in seen:
            seen.add(k)
            out.append(d)
    return out


def _unique(mapping: Mapping[str, ElementSpec]) -> list[ElementSpec]:
    return list({id(s): s for s in mapping.values()}.values())


# ====================================================================== assembly
def _assemble(program: Program, partial: bool = False, note: str = "") -> Any:
    """Model from the program's values: type/range checks, R + T + L, gauss q.

    With ``partial`` return the list of diagnostics (elements with missing values
    are skipped); otherwise raise ModesimError or return the Model.
    """
    values = program.values
    errors: list[Diagnostic] = []
    components: dict[str, Component] = {}
    detectors: dict[str, Detector] = {}
    gauss_entries: list[tuple[_Entry, dict[str, Any]]] = []
    cavities: dict[str, CavitySource] = {}
    variables: dict[str, Any] = {}

    def err(message: str, pos: SourcePos | None, hint: str | None = None) -> None:
        errors.append(Diagnostic(message + note, pos, hint))

    for e in program.entries:
        params: dict[str, Any] = {}
        complete = True
        for p in e.spec.params:
            if not p.numeric:
                params[p.name] = e.struct.get(p.name, None if p.required else p.default)
                continue
            key = f"{e.name}.{p.name}"
            if key not in values:
                complete = False
                continue
            arg = e.args.get(p.name)
            if arg is None and p.name in ("R", "T", "L") and key not in program.fixed:
                # A derived R/T/L: its range is checked with the sum in _surface.
                p = replace(p, domain=None)
            try:
                params[p.name] = coerce_value(values[key], p)
            except _Bad as bad:
                complete = False
                where = arg.value.pos if arg is not None else e.pos
                src = "" if arg is not None or key in program.fixed else " (derived)"
                err(f"{_describe(e.spec, e.name)}: {bad.message}{src}", where, bad.hint)
        if e.spec.name in ("mirror", "beamsplitter"):
            complete = _surface(e, params, values, program, err) and complete
        elif e.spec.name == "modulator" and params.get("mod_type") == "am":
            if params.get("order") not in (None, 1):
                # As FINESSE 3: AM sidebands exist at +-f only.
                arg = e.args.get("order")
                err(
                    f"modulator '{e.name}': amplitude modulation has order 1 only, got "
                    f"order={params['order']}",
                    arg.value.pos if arg else e.pos,
                    "use mod_type=pm for higher orders",
                )
                complete = False
        if not complete:
            continue
        cat = e.spec.category
        if cat == "component":
            ports = () if e.spec is SPACE else e.spec.ports
            components[e.name] = Component(
                e.name, e.spec.name, ports, MappingProxyType(params), e.pos
            )
        elif cat == "detector":
            params.update(e.extra)
            node = params.get("node") if e.spec.name in _SINGLE_NODE_DETECTORS else None
            if e.spec.name == "gouy":
                _check_gouy(e, params, err)
            detectors[e.name] = Detector(e.name, e.spec.name, node, MappingProxyType(params), e.pos)
        elif cat == "variable":
            variables[e.name] = params["value"]
        elif e.spec.name == "gauss":
            gauss_entries.append((e, params))
        elif e.spec.name == "cavity":
            if params["source"] is not None:
                cavities[e.name] = CavitySource(
                    e.name, params["source"], params["via"], params["priority"], e.pos
                )

    lambda0 = values.get("lambda0")
    try:
        lambda0 = coerce_value(lambda0, COMMAND_TABLE["lambda"].params[0])
    except _Bad as bad:
        lam_slot = program.slots["lambda0"]
        err(f"lambda(): {bad.message}", lam_slot.pos, bad.hint)
        lambda0 = None

    gauss: dict[str, GaussSource] = {}
    if lambda0 is not None:
        nr_at = _node_index(program.links, components)
        for e, params in gauss_entries:
            g = _gauss(e, params, lambda0, nr_at, err)
            if g is not None:
                gauss[e.name] = g

    if partial:
        return errors
    if errors:
        raise ModesimError(_sorted(errors), program.source_text)
    cmds = program.commands
    return Model(
        components=MappingProxyType(components),
        links=program.links,
        detectors=MappingProxyType(detectors),
        gauss=MappingProxyType(gauss),
        cavities=MappingProxyType(cavities),
        variables=MappingProxyType(variables),
        lambda0=lambda0,
        modes=cmds["modes"],
        tem=cmds["tem"],
        analysis=cmds["analysis"],
        symmetric_trace=bool(cmds["symmetric"]),
        source_text=program.source_text,
        source_file=program.source_file,
        program=program,
    )


def _surface(e: _Entry, params: dict, values: Mapping, program: Program, err) -> bool:
    """R + T + L = 1 (each in [0, 1], clipped within 1e-12) and Rcx/Rcy."""
    ok = True
    rtl = [params.get(k) for k in ("R", "T", "L")]
    given = [k for k in ("R", "T", "L") if k in e.args]
    if all(isinstance(v, float) for v in rtl) and len(given) != 1:
        what = _describe(e.spec, e.name)
        derived = [
            k
            for k in ("R", "T", "L")
            if k not in e.args and f"{e.name}.{k}" not in program.fixed and len(given) == 2
        ]
        total = sum(rtl)
        bad_derived = [k for k in derived if not (-RTL_CLIP_TOL <= params[k] <= 1 + RTL_CLIP_TOL)]
        if bad_derived:
            k = bad_derived[0]
            a, b = given
            where = e.args[given[-1]].value.pos
            err(
                f"{what}: {a} + {b} = {_fmt(params[a] + params[b])} leaves {k} = 1 - {a} - {b} "
                f"= {_fmt(params[k])}, outside [0, 1]",
                where,
                f"{a} and {b} must add up to at most 1",
            )
            ok = False
        elif not math.isclose(total, 1.0, rel_tol=RTL_SUM_RTOL, abs_tol=RTL_CLIP_TOL):
            where = e.args[given[-1]].value.pos if given else e.pos
            err(
                f"{what}: R + T + L = {_fmt(total)}, not 1 "
                f"(R={_fmt(rtl[0])}, T={_fmt(rtl[1])}, L={_fmt(rtl[2])})",
                where,
                "give only two of R, T, L and let the third follow" if len(given) == 3 else None,
            )
            ok = False
        if ok:
            clipped = [min(1.0, max(0.0, v)) for v in rtl]
            params.update(zip(("R", "T", "L"), clipped, strict=True))
    for plane in ("Rcx", "Rcy"):
        key = f"{e.name}.{plane}"
        if key not in values:
            return False
        v = values[key]
        p = program.slots[key].param
        try:
            params[plane] = coerce_value(v, p)
        except _Bad as bad:
            arg = e.args.get("Rc")
            err(
                f"{_describe(e.spec, e.name)}: {bad.message}",
                arg.value.pos if arg else e.pos,
                bad.hint,
            )
            ok = False
    if ok:
        rcx, rcy = params["Rcx"], params["Rcy"]
        params["Rc"] = rcx if rcx == rcy else (rcx, rcy)
    return ok


def _check_gouy(e: _Entry, params: dict, err) -> None:
    has_path = any(params.get(k) is not None for k in ("from_node", "to_node", "via_node"))
    spaces = params.get("spaces", ())
    if spaces and has_path:
        err(f"gouy '{e.name}': give either spaces or from_node/to_node, not both", e.pos)
    elif not spaces and not has_path:
        err(
            f"gouy '{e.name}': give a list of spaces or from_node=... to_node=...",
            e.pos,
            "e.g. gouy g1 from_node=l1.p1.o to_node=m1.p1.i",
        )
    elif has_path and (params.get("from_node") is None or params.get("to_node") is None):
        err(f"gouy '{e.name}': a path needs both from_node and to_node", e.pos)


def _node_index(links: tuple[Link, ...], components: Mapping[str, Component]) -> dict:
    """(component, port) -> refractive index of the space attached to it."""
    out = {}
    for link in links:
        space = components.get(link.space)
        if space is None:
            continue
        nr = space.params["nr"]
        out[link.a] = nr
        out[link.b] = nr
    return out


def _gauss(e: _Entry, params: dict, lambda0: float, nr_at: dict, err) -> GaussSource | None:
    """q per plane from whichever of w0/z, zr/z, w/Rc, w/S, q was given (x/y
    variants override the plain names): q = z + i zR, zR = pi w0^2 nr / lambda0,
    1/q = 1/Rc - i lambda0 / (pi nr w^2)."""
    node = params["node"]
    if node is None:
        return None
    comp, port, _ = node.split(".")
    nr = nr_at.get((comp, port), 1.0)
    qs = []
    for plane in ("x", "y"):
        given = {}
        for base in _GAUSS_BASES:
            v = params.get(base + plane)
            if v is None:
                v = params.get(base)
            if v is not None:
                given[base] = v
        form = frozenset(given)
        if form not in _GAUSS_FORMS:
            listed = ", ".join(sorted(given)) if given else "nothing"
            err(
                f"gauss '{e.name}': the {plane} plane needs exactly one of: w0 and z; zr and "
                f"z; w and Rc; w and S; q (got {listed})",
                e.pos,
                "e.g. gauss g1 l1.p1.o w0=1m z=0, or w0x/zx and w0y/zy for an astigmatic beam",
            )
            return None
        if form == {"w0", "z"}:
            q = complex(given["z"], math.pi * given["w0"] ** 2 * nr / lambda0)
        elif form == {"zr", "z"}:
            q = complex(given["z"], given["zr"])
        elif form == {"w", "Rc"}:
            q = 1 / complex(1 / given["Rc"], -lambda0 / (math.pi * nr * given["w"] ** 2))
        elif form == {"w", "S"}:
            q = 1 / complex(given["S"], -lambda0 / (math.pi * nr * given["w"] ** 2))
        else:
            q = complex(given["q"])
            if not q.imag > 0 or not cmath.isfinite(q):
                arg = e.args.get("q" + plane) or e.args.get("q")
                err(
                    f"gauss '{e.name}': q = {q} needs a finite, positive imaginary part "
                    "(the Rayleigh range)",
                    arg.value.pos if arg else e.pos,
                )
                return None
        qs.append(q)
    return GaussSource(e.name, node, qs[0], qs[1], params["priority"], e.pos)


# ===================================================================== public API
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
        return _Builder(syntax_tree, source, fname).build()


def apply_overrides(model: Model, overrides: Mapping[str, Any]) -> Model:
    """A new model with parameter values replaced and every dependent expression
    re-evaluated (e.g. ``{'ITM.Rc': 2.0, 'x': 3, 'lambda0': 1550e-9}``).

    Targets are ``elem.param`` (aliases accepted), a var name (``x``,
    ``x.value``) or ``lambda0``. Overridden values stay fixed in the returned
    model's later overrides. Raises :class:`ModesimError` for an unknown target or
    a value that fails the parameter's checks.
    """
    program: Program | None = model.program
    if program is None:
        raise ModesimError.at("this model has no program: it was not built from a layout")
    new_values = dict(program.values)
    fixed = set(program.fixed)
    changed = []
    for target, value in overrides.items():
        key = program.slot_key(str(target))
        if key is None:
            candidates = [k for k in program.slots if not k.endswith(".value")]
            candidates += list(program.var_names)
            raise ModesimError.at(
                f"unknown parameter '{target}'",
                None,
                did_you_mean(str(target), candidates) or "targets are elem.param or a var name",
            )
        if isinstance(value, bool) or not isinstance(value, int | float | complex | tuple):
            try:
                value = complex(value)
                value = value.real if value.imag == 0 else value
            except (TypeError, ValueError):
                raise ModesimError.at(f"override {target} = {value!r} is not a number") from None
        new_values[key] = value
        fixed.add(key)
        changed.append(key)
    # Everything downstream of an overridden slot, re-evaluated in dependency order.
    affected: set[str] = set()
    stack = list(changed)
    while stack:
        k = stack.pop()
        for dep in program.dependents.get(k, ()):
            if dep not in affected:
                affected.add(dep)
                stack.append(dep)
    diags: list[Diagnostic] = []
    for key in program.order:
        if key in affected and key not in fixed:
            d = _eval_slot(program.slots[key], new_values)
            if d is not None:
                diags.append(d)
    if diags:
        raise ModesimError(diags, program.source_text)
    new_program = replace(program, values=MappingProxyType(new_values), fixed=frozenset(fixed))
    note = " (with overrides " + ", ".join(f"{k}={_fmt(v)}" for k, v in overrides.items()) + ")"
    return _assemble(new_program, note=note)


# ======================================================= parameter look-up (public)
def parameter_value(model: Model, target: str) -> Any:
    """The current value of ``target`` ('ITM.Rc', a var name, 'g1.w0', 'lambda0')."""
    program = model.program
    if not isinstance(program, Program):
        return model.parameter_value(target)
    key = program.slot_key(target)
    if key is None:
        candidates = [k for k in program.slots if not k.endswith(".value")]
        raise unknown_parameter(target, [*candidates, *program.var_names])
    return program.values.get(key)


def parameter_unit(model: Model, target: str) -> str:
    """The declared unit of ``target`` ('deg' for ITM.phi; '' for a var)."""
    program = model.program
    if not isinstance(program, Program):
        return model.parameter_unit(target)
    key = program.slot_key(target)
    if key is None:
        raise unknown_parameter(target, list(program.slots))
    slot = program.slots[key]
    for e in program.entries:
        # A var states its own units (var D 0.001 units="1/m").
        if e.name == slot.owner and e.spec.category == "variable":
            return str(e.struct.get("units") or "")
    return slot.param.unit if slot.param is not None else ""
