"""Trace sources (gauss, cavity) and variables."""

from __future__ import annotations

from modesim.elements.spec import ElementSpec, ParamSpec

_PRIORITY = ParamSpec(
    "priority",
    "real",
    "",
    0.0,
    "Trace priority: sources are traced in descending priority, equal priorities "
    "in alphabetical order of their names.",
)


def _beam(name: str, unit: str, doc: str, domain: str | None = None) -> tuple[ParamSpec, ...]:
    """A beam parameter and its x/y (tangential/sagittal) variants, keyword-only."""
    return tuple(
        ParamSpec(
            name + sfx,
            "complex" if name == "q" else "real",
            unit,
            None,
            doc + plane,
            domain=domain,
            keyword_only=True,
        )
        for sfx, plane in (("", ""), ("x", " (x plane)"), ("y", " (y plane)"))
    )


GAUSS = ElementSpec(
    "gauss",
    "source",
    (
        ParamSpec("node", "node", "", doc="Optical node where the beam is set."),
        _PRIORITY,
        *_beam("w0", "m", "Waist radius.", "positive"),
        *_beam("z", "m", "Distance from the waist (z < 0: waist ahead, converging)."),
        *_beam("zr", "m", "Rayleigh range.", "positive"),
        *_beam("w", "m", "Beam radius at the node.", "positive"),
        *_beam("Rc", "m", "Wavefront radius of curvature at the node.", "nonzero"),
        *_beam("S", "1/m", "Wavefront curvature 1/Rc at the node."),
        *_beam("q", "m", "Complex beam parameter q = z + i zR."),
    ),
    doc="A Gaussian beam set at a node. Per plane give exactly one of: w0 and z; zr "
    "and z; w and Rc; w and S; q. The x/y variants (w0x, zy, ...) set one plane and "
    "take precedence over the plain names. zR = pi w0^2 nr / lambda0 with nr the "
    "index of the space at the node; 1/q = 1/Rc - i lambda0 / (pi nr w^2).",
    # Its q needs lambda0 (its checks are skipped when lambda() is bad); the medium
    # scales q and nothing else.
    reads=frozenset({"wavelength"}),
)

CAVITY = ElementSpec(
    "cavity",
    "source",
    (
        ParamSpec(
            "source",
            "port_or_node",
            "",
            doc="Output node (or port: its output node) of a mirror or beamsplitter "
            "where the round trip starts.",
        ),
        ParamSpec(
            "via",
            "node",
            "",
            None,
            "A node on the round trip, to choose among several closed paths.",
        ),
        _PRIORITY,
    ),
    aliases=("cav",),
    doc="An optical cavity: its round-trip eigenmode is a trace source.",
)

VARIABLE = ElementSpec(
    "variable",
    "variable",
    (
        ParamSpec("value", "complex", "", doc="Value (an expression)."),
        ParamSpec("units", "str", "", "", "Units, for documentation only.", keyword_only=True),
        ParamSpec("description", "str", "", None, "Description.", keyword_only=True),
    ),
    aliases=("var",),
    doc="A named value usable in expressions as NAME (or NAME.value, &NAME) and as a sweep target.",
)

SOURCES = (GAUSS, CAVITY)
VARIABLES = (VARIABLE,)
