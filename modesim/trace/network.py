"""The optical network of a model: nodes, directed edges and their ABCD matrices.

Every component port has an input node ``comp.port.i`` and an output node
``comp.port.o``. A directed edge carries light from one node to the next, either *through
a component* (input node -> output node: reflection, transmission, or pass-through) or
*along a space* (output node of one port -> input node of the linked port). The edges and,
for each node, the order of its successors are those of FINESSE 3's optical network
(components register their couplings in a fixed order, e.g. a mirror's p1.i -> p1.o
before p1.i -> p2.o), because the beam trace visits successors in that order.

The refractive index at a node is that of the space attached to its port; at a port with
no space, that of the space on the ports the component's type names instead (a
beamsplitter's other port on the same side of its surface); otherwise 1 (as in FINESSE 3).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cached_property
from types import MappingProxyType

import numpy as np

from modesim.components.base import PROPAGATION, Coupling
from modesim.components.space import Space
from modesim.model.core import Component, Model, node_name

__all__ = ["Edge", "OpticalNetwork", "build_network", "opposite", "split_node"]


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

    ``owner`` is the component (or the space) that carries it; ``coupling`` is the
    owner's :class:`~modesim.components.base.Coupling` (its ports and interaction) and
    ``kind`` that interaction: 'reflection', 'transmission', 'pass' or, along a space,
    'propagation' (:attr:`is_propagation`). ``abcd_x`` / ``abcd_y``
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
    coupling: Coupling = PROPAGATION

    def abcd(self, plane: str) -> np.ndarray:
        """The matrix of plane 'x' or 'y'."""
        return self.abcd_x if plane == "x" else self.abcd_y

    @property
    def is_surface_reflection(self) -> bool:
        return self.kind == "reflection"

    @property
    def is_propagation(self) -> bool:
        """Along a space (from one component's port to the linked port of another)."""
        return self.kind == "propagation"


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


def space_type(comp: Component) -> Space:
    """The type of a link's space (the builder admits only spaces in links)."""
    ctype = comp.type
    if not isinstance(ctype, Space):
        raise TypeError(f"'{comp.name}' carries a link but is a {ctype.name}, not a space")
    return ctype


def build_network(model: Model) -> OpticalNetwork:
    """The optical network of ``model``: nodes, ABCD-carrying edges, successor order.

    Each component's type gives its couplings (in FINESSE 3's registration order), their
    ABCD matrices and where the refractive index at a port comes from; each link's space
    gives the propagation matrix."""
    space_of: dict[tuple[str, str], Component] = {}
    for link in model.links:
        sp = model.components[link.space]
        space_of[link.a] = sp
        space_of[link.b] = sp

    def index_rule(comp: Component) -> Callable[[str], float]:
        """nr(port) at ``comp``: the space attached there, else the type's fallback ports."""

        def nr(port: str) -> float:
            for candidate in comp.type.index_ports(port):
                sp = space_of.get((comp.name, candidate))
                if sp is not None:
                    return space_type(sp).index(sp.params)
            return 1.0

        return nr

    nodes: list[str] = []
    nr: dict[str, float] = {}
    edges: list[Edge] = []
    succ: dict[str, list[str]] = {}

    optical = [c for c in model.components.values() if not c.type.is_space]
    rules = {c.name: index_rule(c) for c in optical}
    for comp in optical:
        for p in comp.ports:
            for d in ("i", "o"):
                n = node_name(comp.name, p, d)
                nodes.append(n)
                nr[n] = rules[comp.name](p)
                succ[n] = []

    for comp in optical:
        ctype = comp.type
        for c in ctype.couplings:
            src = node_name(comp.name, c.source, "i")
            tgt = node_name(comp.name, c.target, "o")
            mx, my, err = ctype.abcd(comp.params, c, rules[comp.name])
            if err is not None:
                err = f"{ctype.name} '{comp.name}': {err}"
            edges.append(
                Edge(src, tgt, comp.name, c.interaction, mx, my, nr[src], nr[tgt], 0.0, err, c)
            )
            succ[src].append(tgt)

    for link in model.links:
        sp = model.components[link.space]
        mx, my, _ = sp.type.abcd(sp.params, PROPAGATION, lambda port: 1.0)
        length = space_type(sp).length(sp.params)
        for (ca, pa), (cb, pb) in ((link.a, link.b), (link.b, link.a)):
            src = node_name(ca, pa, "o")
            tgt = node_name(cb, pb, "i")
            if src not in succ or tgt not in succ:
                continue
            edges.append(Edge(src, tgt, sp.name, "propagation", mx, my, nr[src], nr[tgt], length))
            succ[src].append(tgt)

    return OpticalNetwork(
        nodes=tuple(nodes),
        edges=tuple(edges),
        successors=MappingProxyType({k: tuple(v) for k, v in succ.items()}),
        nr=MappingProxyType(nr),
    )
