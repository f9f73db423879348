"""The optical network of a model: nodes, directed edges and their ABCD matrices.

Every component port has an input node ``comp.port.i`` and an output node
``comp.port.o``. A directed edge carries light from one node to the next, either *through
a component* (input node -> output node: reflection, transmission, or pass-through) or
*along a space* (output node of one port -> input node of the linked port). The edges and,
for each node, the order of its successors are those of FINESSE 3's optical network
(components register their couplings in a fixed order, e.g. a mirror's p1.i -> p1.o
before p1.i -> p2.o), because the beam trace visits successors in that order.

The refractive index at a node is that of the space attached to its port; at a
beamsplitter port with no space, that of the space on the adjacent port of the same
surface (p1 <-> p2, p3 <-> p4); otherwise 1 (as in FINESSE 3).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from types import MappingProxyType

import numpy as np

from modesim.errors import Diagnostic, ModesimError
from modesim.model.core import Component, Model, node_name
from modesim.optics import abcd

__all__ = ["Edge", "OpticalNetwork", "build_network", "opposite", "split_node"]

#: Couplings of each component kind as (from port, to port, interaction), in FINESSE 3's
#: registration order. 'R' reflection, 'T' transmission at a surface, 'P' pass-through.
_COUPLINGS: dict[str, tuple[tuple[str, str, str], ...]] = {
    "laser": (),
    "mirror": (("p1", "p1", "R"), ("p2", "p2", "R"), ("p1", "p2", "T"), ("p2", "p1", "T")),
    "beamsplitter": (
        ("p1", "p2", "R"),
        ("p2", "p1", "R"),
        ("p3", "p4", "R"),
        ("p4", "p3", "R"),
        ("p1", "p3", "T"),
        ("p2", "p4", "T"),
        ("p3", "p1", "T"),
        ("p4", "p2", "T"),
    ),
    "lens": (("p1", "p2", "P"), ("p2", "p1", "P")),
    "alens": (("p1", "p2", "P"), ("p2", "p1", "P")),
    "modulator": (("p1", "p2", "P"), ("p2", "p1", "P")),
    "nothing": (("p1", "p2", "P"), ("p2", "p1", "P")),
    "dbs": (("p1", "p3", "P"), ("p3", "p4", "P"), ("p4", "p2", "P"), ("p2", "p1", "P")),
}

_BS_ADJACENT = {"p1": "p2", "p2": "p1", "p3": "p4", "p4": "p3"}


def split_node(node: str) -> tuple[str, str, str]:
    """``'m1.p2.o'`` -> ``('m1', 'p2', 'o')``."""
    comp, port, direction = node.rsplit(".", 2)
    return comp, port, direction


def opposite(node: str) -> str:
    """The other node of the same port: ``m1.p1.i`` <-> ``m1.p1.o``."""
    return node[:-1] + ("o" if node.endswith(".i") else "i")


@dataclass(frozen=True)
class Edge:
    """One directed optical coupling ``source -> target``.

    ``owner`` is the component (or, for ``kind == 'space'``, the space) that carries it;
    ``kind`` is 'space', 'reflection', 'transmission' or 'pass'. ``abcd_x`` / ``abcd_y``
    are the ray-transfer matrices per plane acting on q/nr (read-only arrays, FINESSE 3
    conventions, see :mod:`modesim.optics.abcd`); ``nr_source`` / ``nr_target`` the indices
    at the two nodes; ``length`` the geometric length (m) for a space, else 0. ``error``
    is set (and the matrices are NaN) when the coupling has no ABCD matrix, i.e. total
    internal reflection at a beamsplitter; tracing through it raises.
    """

    source: str
    target: str
    owner: str
    kind: str
    abcd_x: np.ndarray
    abcd_y: np.ndarray
    nr_source: float
    nr_target: float
    length: float = 0.0
    error: str | None = None

    def abcd(self, plane: str) -> np.ndarray:
        """The matrix of plane 'x' or 'y'."""
        return self.abcd_x if plane == "x" else self.abcd_y

    @property
    def is_surface_reflection(self) -> bool:
        return self.kind == "reflection"


@dataclass(frozen=True)
class OpticalNetwork:
    """Nodes and edges of a model, with FINESSE 3's successor order.

    ``nodes``: every optical node (component order, port order, input before output).
    ``edges``: every directed coupling. ``successors[n]``: targets of edges leaving n, in
    trace order. ``nr[n]``: refractive index at node n.
    """

    nodes: tuple[str, ...]
    edges: tuple[Edge, ...]
    successors: Mapping[str, tuple[str, ...]]
    nr: Mapping[str, float]

    @cached_property
    def edge_map(self) -> Mapping[tuple[str, str], Edge]:
        return MappingProxyType({(e.source, e.target): e for e in self.edges})

    def edge(self, source: str, target: str) -> Edge:
        """The edge source -> target (KeyError if the two nodes are not coupled)."""
        return self.edge_map[(source, target)]

    def has_edge(self, source: str, target: str) -> bool:
        return (source, target) in self.edge_map

    @cached_property
    def predecessors(self) -> Mapping[str, tuple[str, ...]]:
        pred: dict[str, list[str]] = {n: [] for n in self.nodes}
        for e in self.edges:
            pred[e.target].append(e.source)
        return MappingProxyType({k: tuple(v) for k, v in pred.items()})

    def shortest_path(self, source: str, target: str) -> list[str] | None:
        """The node sequence of a shortest directed path source -> ... -> target
        (breadth-first, successors in trace order), or None when there is none."""
        if source == target:
            return [source]
        prev: dict[str, str] = {source: source}
        queue = deque([source])
        while queue:
            u = queue.popleft()
            for v in self.successors.get(u, ()):
                if v in prev:
                    continue
                prev[v] = u
                if v == target:
                    path = [v]
                    while path[-1] != source:
                        path.append(prev[path[-1]])
                    return path[::-1]
                queue.append(v)
        return None


def _param(comp: Component, *names: str, default: float = np.inf) -> float:
    for n in names:
        v = comp.params.get(n)
        if v is not None:
            return float(np.real(v))
    return default


def _curvatures(comp: Component) -> tuple[float, float]:
    """(Rcx, Rcy) of a mirror or beamsplitter, ``inf`` for flat."""
    rc = comp.params.get("Rc")
    rcx = comp.params.get("Rcx")
    rcy = comp.params.get("Rcy")
    if rcx is None or rcy is None:
        if isinstance(rc, (tuple, list)):
            rcx, rcy = rc
        elif rc is not None:
            rcx = rcy = rc
        else:
            rcx = rcy = np.inf
    return float(rcx), float(rcy)


def _readonly(m: np.ndarray) -> np.ndarray:
    m = np.array(m, dtype=float)
    m.setflags(write=False)
    return m


def build_network(model: Model) -> OpticalNetwork:
    """The optical network of ``model``: nodes, ABCD-carrying edges, successor order.

    Raises ModesimError for a component kind that has no optical model in the trace."""
    space_of: dict[tuple[str, str], Component] = {}
    far_end: dict[tuple[str, str], tuple[str, str]] = {}
    for link in model.links:
        sp = model.components[link.space]
        space_of[link.a] = sp
        space_of[link.b] = sp
        far_end[link.a] = link.b
        far_end[link.b] = link.a

    def port_nr(comp: Component, port: str) -> float:
        sp = space_of.get((comp.name, port))
        if sp is not None:
            return _param(sp, "nr", default=1.0)
        if comp.kind == "beamsplitter":
            sp = space_of.get((comp.name, _BS_ADJACENT.get(port, port)))
            if sp is not None:
                return _param(sp, "nr", default=1.0)
        return 1.0

    nodes: list[str] = []
    nr: dict[str, float] = {}
    edges: list[Edge] = []
    succ: dict[str, list[str]] = {}
    problems: list[Diagnostic] = []

    optical = [c for c in model.components.values() if c.kind != "space"]
    for comp in optical:
        if comp.kind not in _COUPLINGS:
            problems.append(
                Diagnostic(
                    f"component '{comp.name}' of kind '{comp.kind}' has no beam-trace model",
                    comp.pos,
                    "use one of: " + ", ".join(sorted(_COUPLINGS)),
                )
            )
            continue
        for p in comp.ports:
            for d in ("i", "o"):
                n = node_name(comp.name, p, d)
                nodes.append(n)
                nr[n] = port_nr(comp, p)
                succ[n] = []
    if problems:
        raise ModesimError(problems, model.source_text)

    for comp in optical:
        for p_from, p_to, kind in _COUPLINGS[comp.kind]:
            if p_from not in comp.ports or p_to not in comp.ports:
                continue
            src = node_name(comp.name, p_from, "i")
            tgt = node_name(comp.name, p_to, "o")
            mx, my, err = _component_abcd(comp, p_from, p_to, kind, nr[src], nr[tgt], port_nr)
            label = {"R": "reflection", "T": "transmission", "P": "pass"}[kind]
            edges.append(Edge(src, tgt, comp.name, label, mx, my, nr[src], nr[tgt], 0.0, err))
            succ[src].append(tgt)

    for link in model.links:
        sp = model.components[link.space]
        L = _param(sp, "L", default=0.0)
        n_sp = _param(sp, "nr", default=1.0)
        m = _readonly(abcd.space(L, n_sp))
        for (ca, pa), (cb, pb) in ((link.a, link.b), (link.b, link.a)):
            src = node_name(ca, pa, "o")
            tgt = node_name(cb, pb, "i")
            if src not in succ or tgt not in succ:
                continue
            edges.append(Edge(src, tgt, sp.name, "space", m, m, nr[src], nr[tgt], L))
            succ[src].append(tgt)

    return OpticalNetwork(
        nodes=tuple(nodes),
        edges=tuple(edges),
        successors=MappingProxyType({k: tuple(v) for k, v in succ.items()}),
        nr=MappingProxyType(nr),
    )


def _component_abcd(comp, p_from, p_to, kind, nr_in, nr_out, port_nr):
    """ABCD matrices (x, y) of one coupling of a component, FINESSE 3 conventions."""
    eye = _readonly(np.eye(2))
    if comp.kind in ("laser", "modulator", "nothing", "dbs"):
        return eye, eye, None
    if comp.kind == "lens":
        m = _readonly(abcd.lens(_param(comp, "f")))
        return m, m, None
    if comp.kind == "alens":
        return (
            _readonly(abcd.lens(_param(comp, "fx"))),
            _readonly(abcd.lens(_param(comp, "fy"))),
            None,
        )
    rcx, rcy = _curvatures(comp)
    if comp.kind == "mirror":
        side2 = p_from == "p2"
        sx, sy = (-rcx, -rcy) if side2 else (rcx, rcy)
        if kind == "R":
            return (
                _readonly(abcd.mirror_reflection(sx, nr_in, "x")),
                _readonly(abcd.mirror_reflection(sy, nr_in, "y")),
                None,
            )
        n1, n2 = port_nr(comp, "p1"), port_nr(comp, "p2")
        if side2:
            n1, n2 = n2, n1
        return (
            _readonly(abcd.mirror_transmission(sx, n1, n2)),
            _readonly(abcd.mirror_transmission(sy, n1, n2)),
            None,
        )
    # beamsplitter
    alpha1 = _param(comp, "alpha", default=0.0)
    # One index per surface side, as FINESSE 3 (p1/p2 share side 1, p3/p4 side 2).
    n_side1 = port_nr(comp, "p1")
    n_side2 = port_nr(comp, "p3")
    plane = str(comp.params.get("plane", "xz") or "xz")
    x_tangential = plane != "yz"
    try:
        alpha2 = float(abcd.refraction_angle(alpha1, n_side1, n_side2))
    except abcd.TotalInternalReflection as exc:
        nan = _readonly(np.full((2, 2), np.nan))
        return nan, nan, f"beamsplitter '{comp.name}': {exc}"
    side2 = p_from in ("p3", "p4")
    sx, sy = (-rcx, -rcy) if side2 else (rcx, rcy)
    alpha = alpha2 if side2 else alpha1
    if kind == "R":
        mx = abcd.beamsplitter_reflection(sx, alpha, nr_in, tangential=x_tangential)
        my = abcd.beamsplitter_reflection(sy, alpha, nr_in, tangential=not x_tangential)
    else:
        mx = abcd.beamsplitter_transmission(sx, alpha, nr_in, nr_out, tangential=x_tangential)
        my = abcd.beamsplitter_transmission(sy, alpha, nr_in, nr_out, tangential=not x_tangential)
    return _readonly(mx), _readonly(my), None
