"""Detectors. Later issues extend :data:`DETECTORS` with new declarations.

FINESSE 3 detectors keep FINESSE 3's parameter names, defaults and positional
order; ``qpd`` and ``bpd`` are modesim's segmented RF photodiodes (paper,
appendix: QPD = sign(x^2 - y^2) rotated by ``angle``; BPD centre radius r).
A detector given a port instead of a node reads the port's input node, as in
FINESSE 3.
"""

from __future__ import annotations

from dataclasses import replace

from modesim.elements.spec import ElementSpec, ParamSpec

INF = float("inf")

_NODE = ParamSpec("node", "node", "", doc="Optical node to read.")
_PDTYPE = ParamSpec(
    "pdtype",
    "enum",
    "",
    None,
    "Segmentation of the diode (FINESSE 3 builtin pdtypes).",
    allowed=("single", "xsplit", "ysplit"),
)
_DIRECTION = ParamSpec(
    "direction", "enum", "", "x", "Plane: x (tangential) or y (sagittal).", allowed=("x", "y")
)
_Q_AS_BP = ParamSpec("q_as_bp", "bool", "", False, "Return q as a beam-parameter object.")

BEAM_PROPERTIES = ("w", "w0", "z", "zr", "gouy", "div", "rc", "s", "q")
CAVITY_PROPERTIES = (
    "length",
    "l",
    "loss",
    "finesse",
    "fsr",
    "fwhm",
    "pole",
    "tau",
    "abcd",
    "g",
    "stability",
    "gouy",
    "modesep",
    "resolution",
    "q",
    "w",
    "w0",
    "z",
    "zr",
    "div",
    "rc",
    "s",
)

PD = ElementSpec(
    "pd",
    "detector",
    (_NODE, replace(_PDTYPE, keyword_only=True)),
    aliases=("power_detector_dc",),
    doc="DC power (W) at a node.",
)

PD1 = ElementSpec(
    "pd1",
    "detector",
    (
        _NODE,
        ParamSpec("f", "real", "Hz", doc="Demodulation frequency."),
        ParamSpec(
            "phase",
            "real",
            "deg",
            None,
            "Demodulation phase; none gives the complex (I + iQ) output.",
        ),
        _PDTYPE,
    ),
    aliases=("power_detector_demod_1",),
    doc="Power demodulated once at f.",
)

PD2 = ElementSpec(
    "pd2",
    "detector",
    (
        _NODE,
        ParamSpec("f1", "real", "Hz", doc="First demodulation frequency."),
        ParamSpec("phase1", "real", "deg", doc="First demodulation phase."),
        ParamSpec("f2", "real", "Hz", doc="Second demodulation frequency."),
        ParamSpec(
            "phase2",
            "real",
            "deg",
            None,
            "Second demodulation phase; none gives the complex output.",
        ),
        _PDTYPE,
    ),
    aliases=("power_detector_demod_2",),
    doc="Power demodulated twice (f1, then f2).",
)

AD = ElementSpec(
    "ad",
    "detector",
    (
        _NODE,
        ParamSpec("f", "real", "Hz", doc="Frequency of the field component."),
        ParamSpec(
            "n", "int", "", None, "HG mode index n (none: sum over modes).", domain="nonnegative"
        ),
        ParamSpec("m", "int", "", None, "HG mode index m.", domain="nonnegative"),
    ),
    aliases=("amplitude_detector",),
    doc="Complex amplitude (sqrt(W)) of one frequency (and mode) at a node.",
)

FD = ElementSpec(
    "fd",
    "detector",
    (_NODE, ParamSpec("f", "real", "Hz", doc="Frequency of the field.")),
    aliases=("field_detector",),
    doc="All HG mode amplitudes of one frequency at a node.",
)

BP = ElementSpec(
    "bp",
    "detector",
    (
        _NODE,
        ParamSpec("prop", "enum", "", doc="Beam property.", allowed=BEAM_PROPERTIES),
        _DIRECTION,
        _Q_AS_BP,
    ),
    aliases=("beam_property_detector",),
    doc="A property of the traced beam at a node (w, w0, z, zr, gouy, div, rc, s, q).",
)

GOUY = ElementSpec(
    "gouy",
    "detector",
    (
        ParamSpec("from_node", "node", "", None, "Start of the path.", keyword_only=True),
        ParamSpec("to_node", "node", "", None, "End of the path.", keyword_only=True),
        ParamSpec(
            "via_node",
            "node",
            "",
            None,
            "A node the path must pass.",
            keyword_only=True,
            aliases=("via",),
        ),
        ParamSpec(
            "direction", "enum", "", "x", "Plane: x or y.", allowed=("x", "y"), keyword_only=True
        ),
    ),
    varargs=ParamSpec("spaces", "space", "", None, "Spaces to sum over (instead of a path)."),
    doc="Accumulated Gouy phase (deg) over a sequence of spaces (positional) or along "
    "the path from_node -> to_node.",
)

MMD = ElementSpec(
    "mmd",
    "detector",
    (
        ParamSpec("node1", "node", "", doc="Node the beam comes from."),
        ParamSpec("node2", "node", "", doc="Node the beam goes to."),
        _DIRECTION,
        ParamSpec(
            "percent", "bool", "", False, "Give the mismatch in percent.", aliases=("in_percent",)
        ),
    ),
    doc="Mode mismatch between the beam propagated node1 -> node2 and the beam traced at node2.",
)

CP = ElementSpec(
    "cp",
    "detector",
    (
        ParamSpec("cavity", "element", "", doc="The cavity.", allowed=("cavity",)),
        ParamSpec("prop", "enum", "", doc="Cavity property.", allowed=CAVITY_PROPERTIES),
        _DIRECTION,
        _Q_AS_BP,
    ),
    aliases=("cavity_property_detector",),
    doc="A property of a cavity (fsr, finesse, gouy, g, q, w0, ...).",
)

_F_OPT = ParamSpec("f", "real", "Hz", None, "Demodulation frequency (none: DC).")
_PHASE_OPT = ParamSpec(
    "phase", "real", "deg", None, "Demodulation phase (none: complex I + iQ output)."
)
_ANGLE = ParamSpec(
    "angle", "real", "deg", 0.0, "Rotation of the segment pattern about the beam axis."
)
_RADIUS = ParamSpec(
    "radius", "real", "m", INF, "Radius of the diode's active area.", domain="positive"
)

QPD = ElementSpec(
    "qpd",
    "detector",
    (
        _NODE,
        _F_OPT,
        _PHASE_OPT,
        _ANGLE,
        ParamSpec(
            "gap",
            "real",
            "m",
            0.0,
            "Width of the dead gap between quadrants.",
            domain="nonnegative",
        ),
        _RADIUS,
    ),
    doc="modesim's quadrant photodiode: outputs of the four quadrants and their "
    "pitch, yaw, sum and diagonal (x^2 - y^2, mode-matching) combinations.",
)

BPD = ElementSpec(
    "bpd",
    "detector",
    (
        _NODE,
        _F_OPT,
        _PHASE_OPT,
        ParamSpec(
            "r",
            "real",
            "m",
            None,
            "Radius of the central segment (none: rw times the beam radius).",
            domain="positive",
        ),
        ParamSpec(
            "rw",
            "real",
            "",
            0.70710678,
            "Central radius as a fraction of the beam radius w when r is none "
            "(1/sqrt(2) maximises the mode-mismatch signal).",
            domain="positive",
        ),
        ParamSpec("outer", "int", "", 3, "Number of outer ring segments.", domain="atleast1"),
        _ANGLE,
        _RADIUS,
    ),
    doc="modesim's bullseye photodiode: a central disc and outer ring segments; the "
    "mode-matching signal is centre minus ring.",
)

DETECTORS = (PD, PD1, PD2, AD, FD, BP, GOUY, MMD, CP, QPD, BPD)
