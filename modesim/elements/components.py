"""Optical components: laser, modulator, space, mirror, beamsplitter, lens,
alens, nothing, dbs (names, defaults and positional order as FINESSE 3.0.2)."""

from __future__ import annotations

from modesim.elements.spec import ElementSpec, ParamSpec

INF = float("inf")

_R = ParamSpec(
    "R",
    "real",
    "",
    None,
    "Power reflectivity; any two of R, T, L (the third is "
    "1 minus the others; none given: R = T = 0.5, L = 0).",
    domain="unit",
)
_T = ParamSpec("T", "real", "", None, "Power transmissivity.", domain="unit")
_L = ParamSpec("L", "real", "", None, "Power loss.", domain="unit")
_PHI = ParamSpec(
    "phi",
    "real",
    "deg",
    0.0,
    "Microscopic tuning (360 deg = one wavelength lambda0 of displacement along "
    "the surface normal).",
)
_RC = ParamSpec(
    "Rc",
    "real_or_pair",
    "m",
    INF,
    "Radius of curvature; [Rcx, Rcy] for an astigmatic surface. Positive: concave "
    "on the p1 side (FINESSE 3 sign). inf = flat.",
    domain="nonzero",
)
_XBETA = ParamSpec("xbeta", "real", "rad", 0.0, "Misalignment (yaw) about the y axis.")
_YBETA = ParamSpec("ybeta", "real", "rad", 0.0, "Misalignment (pitch) about the x axis.")

LASER = ElementSpec(
    "laser",
    "component",
    (
        ParamSpec("P", "real", "W", 1.0, "Output power.", domain="nonnegative"),
        ParamSpec("f", "real", "Hz", 0.0, "Frequency offset from the reference lambda0."),
        ParamSpec("phase", "real", "deg", 0.0, "Phase of the output field."),
    ),
    aliases=("l",),
    ports=("p1",),
    doc="A laser: a source of light at one port. Mode content is HG00 unless set by tem().",
)

MODULATOR = ElementSpec(
    "modulator",
    "component",
    (
        ParamSpec("f", "real", "Hz", doc="Modulation frequency."),
        ParamSpec("midx", "real", "", doc="Modulation index.", domain="nonnegative"),
        ParamSpec("order", "int", "", 1, "Number of sideband orders.", domain="atleast1"),
        ParamSpec(
            "mod_type",
            "enum",
            "",
            "pm",
            "Phase (pm) or amplitude (am) modulation.",
            allowed=("pm", "am"),
        ),
        ParamSpec("phase", "real", "deg", 0.0, "Phase of the modulation."),
    ),
    aliases=("mod",),
    ports=("p1", "p2"),
    doc="An electro-optic modulator adding sidebands at +-f, +-2f, ... (up to order).",
)

SPACE = ElementSpec(
    "space",
    "component",
    (
        ParamSpec("portA", "port", "", doc="First port (comp.port)."),
        ParamSpec("portB", "port", "", doc="Second port (comp.port)."),
        ParamSpec("L", "real", "m", 0.0, "Length.", domain="nonnegative"),
        ParamSpec("nr", "real", "", 1.0, "Index of refraction.", domain="positive"),
    ),
    aliases=("s",),
    doc="Free propagation between two ports: the output node of each feeds the input "
    "node of the other.",
)

MIRROR = ElementSpec(
    "mirror",
    "component",
    (_R, _T, _L, _PHI, _RC, _XBETA, _YBETA),
    aliases=("m",),
    ports=("p1", "p2"),
    derived=("Rcx", "Rcy"),
    doc="A thin mirror; p1 is the front surface, p2 the back.",
)

BEAMSPLITTER = ElementSpec(
    "beamsplitter",
    "component",
    (
        _R,
        _T,
        _L,
        _PHI,
        ParamSpec("alpha", "real", "deg", 0.0, "Angle of incidence (-90 <= alpha <= 90)."),
        _RC,
        _XBETA,
        _YBETA,
        ParamSpec(
            "plane",
            "enum",
            "",
            "xz",
            "Plane of incidence: xz (the beam is deflected in x, the tangential plane) or yz.",
            allowed=("xz", "yz"),
        ),
    ),
    aliases=("bs",),
    ports=("p1", "p2", "p3", "p4"),
    derived=("Rcx", "Rcy"),
    doc="A thin beamsplitter at angle of incidence alpha: p1 <-> p2 and p3 <-> p4 in "
    "reflection, p1 <-> p3 and p2 <-> p4 in transmission.",
)

LENS = ElementSpec(
    "lens",
    "component",
    (ParamSpec("f", "real", "m", INF, "Focal length (inf: no lens).", domain="nonzero"),),
    ports=("p1", "p2"),
    doc="A thin lens, ABCD [[1, 0], [-1/f, 1]] in both planes.",
)

ALENS = ElementSpec(
    "alens",
    "component",
    (
        ParamSpec(
            "fx", "real", "m", INF, "Focal length in the x (tangential) plane.", domain="nonzero"
        ),
        ParamSpec(
            "fy", "real", "m", INF, "Focal length in the y (sagittal) plane.", domain="nonzero"
        ),
    ),
    ports=("p1", "p2"),
    doc="An astigmatic (e.g. cylindrical) thin lens with separate focal lengths per plane.",
)

NOTHING = ElementSpec(
    "nothing",
    "component",
    (),
    ports=("p1", "p2"),
    doc="An empty point joining two spaces (a place to put detectors).",
)

DBS = ElementSpec(
    "dbs",
    "component",
    (),
    aliases=("directional_beamsplitter",),
    ports=("p1", "p2", "p3", "p4"),
    doc="A directional beamsplitter (circulator): p1 -> p3, p3 -> p4, p4 -> p2, "
    "p2 -> p1; used for pick-offs.",
)

COMPONENTS = (LASER, MODULATOR, SPACE, MIRROR, BEAMSPLITTER, LENS, ALENS, NOTHING, DBS)
