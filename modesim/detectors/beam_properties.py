"""Trace-only detectors: ``bp``, ``gouy``, ``mmd`` and ``cp`` (no fields needed).

Definitions and units are FINESSE 3's, so outputs compare one to one:

``bp NAME NODE PROP [direction]`` -- a property of the traced beam at NODE in plane x|y:
    w (m, beam radius), w0 (m, waist radius), z (m, Re q: distance from the waist),
    zr (m, Im q), gouy (rad, atan2(Re q, Im q): the beam's own Gouy phase relative to its
    waist, *not* an accumulated phase), div (rad, lambda0/(pi w0)), rc (m, wavefront
    radius of curvature; inf at a waist, where FINESSE 3.0.2's detector gives nan),
    s (1/m, curvature 1/rc), q (complex, m).
``gouy NAME from_node=A to_node=B [via_node=C] [direction]`` or ``gouy NAME S1 S2 ...`` --
    the Gouy phase (deg) accumulated over the spaces of the path A -> B (or over the named
    spaces, each in its portA -> portB direction): the sum of |psi(q at the end) - psi(q at
    the start)| per space. In asymmetric trace mode the path's own direction of travel is
    used, so a backward beam gets its own Gouy phase.
``mmd NAME NODE1 NODE2 [direction] [percent]`` -- mode mismatch at the component coupling
    NODE1 (input) -> NODE2 (output): q1 propagated through the coupling's ABCD matrix
    against the traced q2, M = |q1' - q2|^2 / |q1' - conj(q2)|^2 (fraction, or percent).
``cp NAME CAVITY PROP [direction]`` -- a cavity property: length (round-trip optical
    length, m), loss, finesse, fsr (Hz), fwhm (Hz), pole (Hz), tau (s), abcd (2x2),
    g/stability, gouy (round-trip, deg), modesep (Hz), resolution, and at the cavity's
    source node q, w, w0, z, zr, div, rc, s (as for bp).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

# The properties each detector accepts are declared once, with the detector.
from modesim.elements.detectors import BEAM_PROPERTIES, CAVITY_PROPERTIES
from modesim.errors import ModesimError, did_you_mean
from modesim.model.core import Detector, Model
from modesim.optics import abcd, gaussian
from modesim.trace.cavity import CavityProperties
from modesim.trace.tracer import BeamTrace

__all__ = [
    "BEAM_PROPERTIES",
    "CAVITY_PROPERTIES",
    "accumulated_gouy",
    "beam_property",
    "cavity_property",
    "compute",
    "evaluate",
    "mode_mismatch",
    "output_units",
]


def beam_property(q: complex | np.ndarray, prop: str, lambda0: float, nr: float = 1.0) -> Any:
    """The ``bp`` property ``prop`` of beam parameter(s) q (see module doc for units)."""
    p = prop.lower()
    if p == "q":
        return q
    funcs = {
        "w": lambda: gaussian.beam_size(q, lambda0, nr),
        "w0": lambda: gaussian.waist_size(q, lambda0, nr),
        "z": lambda: gaussian.waist_position(q),
        "zr": lambda: gaussian.rayleigh_range(q),
        "gouy": lambda: gaussian.gouy_phase(q),
        "div": lambda: gaussian.divergence(q, lambda0, nr),
        "rc": lambda: gaussian.radius_of_curvature(q),
        "s": lambda: gaussian.defocus(q),
    }
    if p not in funcs:
        raise ModesimError.at(
            f"unknown beam property '{prop}'",
            None,
            did_you_mean(prop, BEAM_PROPERTIES) or "one of: " + ", ".join(BEAM_PROPERTIES),
        )
    v = funcs[p]()
    return float(v) if np.ndim(v) == 0 else v


def cavity_property(cp: CavityProperties, prop: str, plane: str, lambda0: float) -> Any:
    """The ``cp`` property ``prop`` of a cavity in plane 'x' or 'y'."""
    p = prop.lower()
    scalars = {
        "length": cp.length,
        "l": cp.length,
        "loss": cp.loss,
        "finesse": cp.finesse,
        "fsr": cp.fsr,
        "fwhm": cp.fwhm,
        "pole": cp.pole,
        "tau": cp.tau,
    }
    if p in scalars:
        return scalars[p]
    x = plane == "x"
    if p == "abcd":
        return np.array(cp.abcd_x if x else cp.abcd_y)
    if p in ("g", "stability"):
        return cp.g_x if x else cp.g_y
    if p == "gouy":
        return cp.gouy_x if x else cp.gouy_y
    if p == "modesep":
        return cp.modesep_x if x else cp.modesep_y
    if p == "resolution":
        return cp.resolution_x if x else cp.resolution_y
    if p in BEAM_PROPERTIES:
        return beam_property(cp.q_x if x else cp.q_y, p, lambda0, cp.nr)
    raise ModesimError.at(
        f"unknown cavity property '{prop}'",
        None,
        did_you_mean(prop, CAVITY_PROPERTIES) or "one of: " + ", ".join(CAVITY_PROPERTIES),
    )


def accumulated_gouy(trace: BeamTrace, edges: Sequence[tuple[str, str]], plane: str) -> float:
    """Sum of the Gouy phases (deg) of the traced beam over space edges (source, target),
    each in its direction of travel; non-space edges contribute nothing."""
    i = 0 if plane == "x" else 1
    total = 0.0
    for e in edges:
        g = trace.space_gouy.get(tuple(e))
        if g is not None:
            # FINESSE 3 takes |psi2 - psi1|; a space of positive length gives psi2 > psi1.
            total += abs(g[i])
    return math.degrees(total)


def mode_mismatch(
    trace: BeamTrace, node1: str, node2: str, plane: str = "x", percent: bool = False
) -> float:
    """``mmd``: mismatch at the component coupling node1 (input) -> node2 (output),
    |q1' - q2|^2 / |q1' - conj(q2)|^2 with q1' = ABCD(q1); times 100 if ``percent``."""
    net = trace.network
    if not net.has_edge(node1, node2) or net.edge(node1, node2).kind == "space":
        raise ModesimError.at(
            f"mmd: {node1} -> {node2} is not a coupling through a component",
            None,
            "give an input node and an output node of the same component, e.g. m1.p1.i m1.p1.o",
        )
    e = net.edge(node1, node2)
    M = e.abcd(plane)
    q1 = trace.q(node1, plane)
    q1p = abcd.propagate_q(M, q1, e.nr_source, e.nr_target)
    mm = float(gaussian.mismatch(q1p, trace.q(node2, plane)))
    return 100.0 * mm if percent else mm


def _node(name: str, default_dir: str) -> str:
    return name if name.endswith((".i", ".o")) else f"{name}.{default_dir}"


def compute(trace: BeamTrace, model: Model, det: Detector) -> Any:
    """The output of a trace-only detector (kind bp, gouy, mmd or cp) for ``trace``."""
    p = det.params
    plane = str(p.get("direction") or "x")
    try:
        if det.kind == "bp":
            node = _node(det.node or str(p.get("node")), "o")
            return beam_property(
                trace.q(node, plane), str(p["prop"]), trace.lambda0, trace.nr[node]
            )
        if det.kind == "cp":
            cav = str(p["cavity"])
            if cav not in trace.cavities:
                raise ModesimError.at(f"cp '{det.name}': no cavity '{cav}'", det.pos)
            return cavity_property(trace.cavities[cav], str(p["prop"]), plane, trace.lambda0)
        if det.kind == "mmd":
            n1 = _node(str(p["node1"]), "i")
            n2 = _node(str(p["node2"]), "o")
            return mode_mismatch(trace, n1, n2, plane, bool(p.get("percent", False)))
        if det.kind == "gouy":
            return accumulated_gouy(trace, _gouy_edges(trace, model, det), plane)
    except ModesimError as exc:
        if exc.diagnostics and exc.diagnostics[0].pos is None and det.pos is not None:
            d = exc.diagnostics[0]
            raise ModesimError.at(
                f"{det.kind} '{det.name}': {d.message}", det.pos, d.suggestion
            ) from None
        raise
    raise ModesimError.at(f"'{det.kind}' is not a trace-only detector", det.pos)


def _gouy_edges(trace: BeamTrace, model: Model, det: Detector) -> list[tuple[str, str]]:
    p = det.params
    spaces = p.get("spaces") or ()
    if isinstance(spaces, str):
        spaces = (spaces,)
    if spaces:
        out = []
        for name in spaces:
            sp = model.components.get(str(name))
            link = next((lk for lk in model.links if lk.space == str(name)), None)
            if sp is None or sp.kind != "space" or link is None:
                raise ModesimError.at(f"no space named '{name}'", det.pos)
            out.append((f"{link.a[0]}.{link.a[1]}.o", f"{link.b[0]}.{link.b[1]}.i"))
        return out
    start = p.get("from_node")
    end = p.get("to_node")
    if start is None or end is None:
        raise ModesimError.at(
            "give either spaces or both from_node and to_node", det.pos, "e.g. from_node=L0.p1.o"
        )
    start, end = _node(str(start), "o"), _node(str(end), "i")
    via = p.get("via_node")
    net = trace.network
    legs = [start] + ([_node(str(via), "i")] if via else []) + [end]
    nodes: list[str] = [start]
    for a, b in itertools.pairwise(legs):
        seg = net.shortest_path(a, b)
        if seg is None:
            raise ModesimError.at(f"no optical path from {a} to {b}", det.pos)
        nodes += seg[1:]
    return list(itertools.pairwise(nodes))


def evaluate(det: Detector, model: Model, trace: BeamTrace | None) -> Any:
    """:func:`compute` with the argument order of modesim.detectors.outputs; ModesimError
    when the layout has nothing to trace from."""
    if trace is None:
        raise ModesimError.at(
            f"{det.kind} '{det.name}' needs a beam trace but the layout has no gauss or cavity",
            det.pos,
            "add a gauss beam or a cavity",
        )
    return compute(trace, model, det)


_BP_UNITS = {
    "w": "m",
    "w0": "m",
    "z": "m",
    "zr": "m",
    "rc": "m",
    "q": "m",
    "gouy": "rad",
    "div": "rad",
    "s": "1/m",
}
_CP_UNITS = {
    "length": "m",
    "l": "m",
    "loss": "",
    "finesse": "",
    "fsr": "Hz",
    "fwhm": "Hz",
    "pole": "Hz",
    "modesep": "Hz",
    "tau": "s",
    "abcd": "",
    "g": "",
    "stability": "",
    "resolution": "",
    "gouy": "deg",
}


def output_units(det: Detector) -> tuple[str, str]:
    """(units, numpy dtype name) of a trace-only detector's output. ``cp ... abcd`` is a
    2x2 float array per point."""
    p = det.params
    if det.kind == "gouy":
        return "deg", "float64"
    if det.kind == "mmd":
        return ("%" if p.get("percent") else ""), "float64"
    prop = str(p.get("prop", "")).lower()
    dtype = "complex128" if prop == "q" else "float64"
    if det.kind == "bp":
        return _BP_UNITS.get(prop, ""), dtype
    if det.kind == "cp":
        return _CP_UNITS.get(prop, _BP_UNITS.get(prop, "")), dtype
    raise ModesimError.at(f"'{det.kind}' is not a trace-only detector", det.pos)
