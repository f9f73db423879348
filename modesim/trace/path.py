"""The traced beam along a path of nodes: one row per component passed (Table 1 form).

A path is a sequence of optical nodes joined by edges of the network: output node ->
(space) -> input node -> (component) -> output node -> ... Rows are taken at the start
node, at every input node (the beam arriving at a component) and at the end node when it
is an output node. Along the way the geometric distance z (sum of the space lengths L)
and the Gouy phase of each plane (the space Gouy phases of the traced beam in the
direction of travel, :attr:`BeamTrace.space_gouy`) accumulate.

Without an explicit end, the *main path* from the start goes straight on: at each
component it takes the first transmission or pass-through coupling (a mirror's or
beamsplitter's transmitted beam, a lens's output), until a node with no way on, or a node
already visited.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from modesim.errors import ModesimError, did_you_mean
from modesim.model.core import Model
from modesim.optics import gaussian
from modesim.trace.network import split_node
from modesim.trace.tracer import BeamTrace

__all__ = ["PathRow", "beam_along_path", "main_path", "path_nodes"]


@dataclass(frozen=True)
class PathRow:
    """The beam at one node of a path.

    ``z`` (m) from the start; ``wx``/``wy`` beam radii (m); ``gouy_x``/``gouy_y``
    accumulated Gouy phase (deg) since the start; ``rcx``/``rcy`` wavefront radii of
    curvature (m, ``inf`` at a waist); ``qx``/``qy`` the traced beam parameters (m)."""

    name: str
    node: str
    z: float
    wx: float
    wy: float
    gouy_x: float
    gouy_y: float
    rcx: float
    rcy: float
    qx: complex
    qy: complex

    def as_json(self) -> dict:
        """The JSON form used by ``modesim trace --json`` (complex as [re, im])."""
        return {
            "name": self.name,
            "node": self.node,
            "z": self.z,
            "wx": self.wx,
            "wy": self.wy,
            "gouy_x": self.gouy_x,
            "gouy_y": self.gouy_y,
            "qx": [self.qx.real, self.qx.imag],
            "qy": [self.qy.real, self.qy.imag],
        }


def _check_node(trace: BeamTrace, node: str, what: str) -> str:
    if node in trace.nr:
        return node
    # A port name: start from its output node, end at its input node.
    guess = node + (".o" if what == "from" else ".i")
    if guess in trace.nr:
        return guess
    raise ModesimError.at(
        f"--{what}: no optical node '{node}'",
        None,
        did_you_mean(node, list(trace.nodes)) or "give a node such as L0.p1.o or m1.p1.i",
    )


def main_path(trace: BeamTrace, start: str) -> list[str]:
    """The straight-on path from ``start`` (see module doc)."""
    net = trace.network
    path = [start]
    seen = {start}
    node = start
    while True:
        nxt = None
        for tgt in net.successors.get(node, ()):
            e = net.edge(node, tgt)
            if e.kind in ("propagation", "pass", "transmission"):
                nxt = tgt
                break
        if nxt is None or nxt in seen:
            return path
        path.append(nxt)
        seen.add(nxt)
        node = nxt


def path_nodes(
    model: Model, trace: BeamTrace, start: str | None = None, end: str | None = None
) -> list[str]:
    """The node sequence from ``start`` (default: the first laser's output node) to
    ``end`` (shortest path; default: the main path). Raises ModesimError for unknown
    nodes or when ``end`` cannot be reached from ``start``."""
    if start is None:
        emitters = model.emitters()
        if not emitters:
            raise ModesimError.at(
                "no laser to start the path from", None, "give the start node with --from"
            )
        name, em = next(iter(emitters.items()))
        start = model.components[name].node(em.port, "o")
    else:
        start = _check_node(trace, start, "from")
    if end is None:
        return main_path(trace, start)
    end = _check_node(trace, end, "to")
    path = trace.network.shortest_path(start, end)
    if path is None:
        raise ModesimError.at(
            f"no optical path from {start} to {end}",
            None,
            "the beam travels from output nodes (.o) along spaces into input nodes (.i)",
        )
    return path


def beam_along_path(trace: BeamTrace, nodes: list[str], include_end: bool = False) -> list[PathRow]:
    """Rows of the traced beam along ``nodes`` (consecutive nodes must be coupled): at the
    start, at every input node, and at the last node if ``include_end``."""
    net = trace.network
    lam = trace.lambda0
    z = 0.0
    gx = gy = 0.0
    rows = []

    def row(node: str) -> PathRow:
        qx, qy = trace.qx[node], trace.qy[node]
        nr = trace.nr[node]
        return PathRow(
            name=split_node(node)[0],
            node=node,
            z=z,
            wx=float(gaussian.beam_size(qx, lam, nr)),
            wy=float(gaussian.beam_size(qy, lam, nr)),
            gouy_x=math.degrees(gx),
            gouy_y=math.degrees(gy),
            rcx=float(gaussian.radius_of_curvature(qx)),
            rcy=float(gaussian.radius_of_curvature(qy)),
            qx=qx,
            qy=qy,
        )

    rows.append(row(nodes[0]))
    for a, b in itertools.pairwise(nodes):
        e = net.edge(a, b)
        if e.is_propagation:
            z += e.length
            dx, dy = trace.space_gouy[(a, b)]
            gx += dx
            gy += dy
        if b.endswith(".i") or (include_end and b == nodes[-1]):
            rows.append(row(b))
    return rows
