"""Declarations of elements and their parameters.

One :class:`ElementSpec` per element (component, source, detector, variable) or
command. The declaration drives everything that is generic: matching positional
and keyword arguments, type and range checks, defaults, did-you-mean
suggestions for misspelt names, and the generated language reference
(``python -m modesim.reference``). Names, parameter names, defaults,
units and positional order follow FINESSE 3.0.2's element signatures.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


class _Required:
    """Marker default of a parameter that must be given."""

    _instance = None

    def __new__(cls):
        if cls._instance is None:
            cls._instance = super().__new__(cls)
        return cls._instance

    def __repr__(self) -> str:
        return "REQUIRED"


#: Default of a required parameter.
REQUIRED: Any = _Required()

#: Parameter types understood by the model builder. Numeric types accept
#: expressions; the others take names or literals.
PARAM_TYPES = {
    "real": "real number",
    "complex": "complex number",
    "int": "integer",
    "bool": "true or false",
    "enum": "one of a fixed set of words",
    "str": "string",
    "real_or_pair": "real number or [x, y] pair",
    "node": "optical node (comp.port.i or comp.port.o)",
    "output_node": "optical output node, or a port (its output node)",
    "detector_expr": "expression of other detectors' outputs",
    "port": "port (comp.port)",
    "port_or_node": "port or optical node",
    "element": "element name",
    "param_ref": "parameter reference (elem.param or a var)",
    "modes": "mode selection (off, even, odd, x, y or [[n, m], ...])",
    "mode_list": "mode pair [n, m], string 'nm' or list of these",
    "link_item": "component, port or length (m)",
    "space": "space name",
    "dof_item": "parameter reference or constant amplitude (pairs)",
}

#: Checks on numeric values (applied after evaluation).
DOMAINS = {
    "positive": "> 0",
    "nonnegative": ">= 0",
    "nonzero": "!= 0",
    "unit": "in [0, 1]",
    "atleast1": ">= 1",
}


@dataclass(frozen=True)
class ParamSpec:
    """One parameter of an element or command.

    ``type`` is a key of :data:`PARAM_TYPES`; ``unit`` the SI unit ('' if
    dimensionless, 'deg' for degrees); ``default`` :data:`REQUIRED`, ``None``
    (optional, written ``none``) or a value; ``allowed`` the words of an enum (or
    the element kinds an 'element' parameter may name); ``domain`` a key of
    :data:`DOMAINS`; ``keyword_only`` parameters cannot be given by position;
    ``aliases`` are alternative keyword names.
    """

    name: str
    type: str
    unit: str = ""
    default: Any = REQUIRED
    doc: str = ""
    allowed: tuple[str, ...] = ()
    domain: str | None = None
    keyword_only: bool = False
    aliases: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.type not in PARAM_TYPES:
            raise ValueError(f"unknown parameter type {self.type!r} for {self.name!r}")
        if self.domain is not None and self.domain not in DOMAINS:
            raise ValueError(f"unknown domain {self.domain!r} for {self.name!r}")

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    @property
    def numeric(self) -> bool:
        """Whether the value is a number that may be an expression (and a
        reference target / sweep target)."""
        return self.type in ("real", "complex", "int", "real_or_pair")


#: What an element's checks may read beyond its own arguments (:attr:`ElementSpec.reads`).
_READS = frozenset({"ports", "wavelength", "model"})
#: The default of :attr:`ElementSpec.reads`, replaced by the category's at declaration.
_BY_CATEGORY: frozenset[str] = frozenset({"(by category)"})


@dataclass(frozen=True)
class ElementSpec:
    """An element (``KIND NAME args...``) or a command (``name(args...)``).

    ``category`` is 'component', 'source', 'detector', 'variable', 'control' (locks,
    degrees of freedom) or 'command'.
    ``params`` in positional order. ``varargs`` takes any number of extra
    positional arguments (``link`` items, ``gouy`` spaces). ``ports`` of
    components, as in FINESSE 3. ``derived`` names values the builder adds to
    ``params`` (e.g. a mirror's Rcx and Rcy). ``singular`` commands may appear
    once (a second one is an error). ``reads`` says what the element's checks read
    beyond its own arguments and the elements these name: 'ports' (which space took a
    port first: a space), 'wavelength' (lambda0: a gauss beam) or 'model' (anything
    else); by default nothing for components, detectors and variables, 'model' for the
    other categories.
    """

    name: str
    category: str
    params: tuple[ParamSpec, ...] = ()
    aliases: tuple[str, ...] = ()
    ports: tuple[str, ...] = ()
    doc: str = ""
    varargs: ParamSpec | None = None
    derived: tuple[str, ...] = ()
    singular: bool = False
    reads: frozenset[str] = field(default_factory=lambda: _BY_CATEGORY)
    _by_key: dict[str, ParamSpec] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )
    _positional: tuple[ParamSpec, ...] = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.category not in (
            "component",
            "source",
            "detector",
            "variable",
            "control",
            "command",
        ):
            raise ValueError(f"unknown category {self.category!r} for {self.name!r}")
        if self.reads is _BY_CATEGORY:
            own = self.category in ("component", "detector", "variable")
            object.__setattr__(self, "reads", frozenset() if own else frozenset({"model"}))
        elif not self.reads <= _READS:
            raise ValueError(f"{self.name!r} reads {sorted(self.reads - _READS)}: unknown")
        keys: dict[str, ParamSpec] = {}
        for p in self.params:
            for key in (p.name, *p.aliases):
                if key in keys:
                    raise ValueError(f"duplicate parameter {key!r} in {self.name!r}")
                keys[key] = p
        # A frozen dataclass: fill the lookup tables once, at declaration time.
        object.__setattr__(self, "_by_key", keys)
        object.__setattr__(self, "_positional", tuple(p for p in self.params if not p.keyword_only))

    @property
    def names(self) -> tuple[str, ...]:
        """Canonical name followed by the aliases."""
        return (self.name, *self.aliases)

    @property
    def positional(self) -> tuple[ParamSpec, ...]:
        """Parameters that may be given by position, in order."""
        return self._positional

    def param(self, key: str) -> ParamSpec | None:
        """The parameter named ``key`` (or one of its aliases), or None."""
        return self._by_key.get(key)

    @property
    def keywords(self) -> tuple[str, ...]:
        """Every accepted keyword (canonical names and aliases)."""
        return tuple(self._by_key)

    @property
    def is_statement(self) -> bool:
        """Written ``KIND NAME args`` (not a function-style command)."""
        return self.category != "command"
