"""Hand-built Model objects for the beam-trace tests (independent of the layout parser).

Each helper returns a :class:`modesim.model.core.Component` with FINESSE 3's ports and
parameter names; :func:`build` joins them with spaces into a :class:`Model`.
"""

from __future__ import annotations

import math

from modesim.model.core import (
    CavitySource,
    Component,
    GaussSource,
    Link,
    Model,
    frozen_map,
)

INF = math.inf


def laser(name: str, P: float = 1.0) -> Component:
    return Component(name, "laser", ("p1",), frozen_map({"P": P, "f": 0.0, "phase": 0.0}))


def nothing(name: str) -> Component:
    return Component(name, "nothing", ("p1", "p2"), frozen_map({}))


def lens(name: str, f: float) -> Component:
    return Component(name, "lens", ("p1", "p2"), frozen_map({"f": f}))


def alens(name: str, fx: float = INF, fy: float = INF) -> Component:
    return Component(name, "alens", ("p1", "p2"), frozen_map({"fx": fx, "fy": fy}))


def modulator(name: str, f: float = 9e6, midx: float = 0.1) -> Component:
    p = {"f": f, "midx": midx, "order": 1, "mod_type": "pm", "phase": 0.0}
    return Component(name, "modulator", ("p1", "p2"), frozen_map(p))


def dbs(name: str) -> Component:
    return Component(name, "dbs", ("p1", "p2", "p3", "p4"), frozen_map({}))


def _surface(R, T, Rc):
    rcx, rcy = (Rc, Rc) if not isinstance(Rc, tuple) else Rc
    return {
        "R": R,
        "T": T,
        "L": 1.0 - R - T,
        "phi": 0.0,
        "Rc": Rc,
        "Rcx": rcx,
        "Rcy": rcy,
        "xbeta": 0.0,
        "ybeta": 0.0,
    }


def mirror(name: str, R: float = 0.9, T: float = 0.1, Rc=INF) -> Component:
    return Component(name, "mirror", ("p1", "p2"), frozen_map(_surface(R, T, Rc)))


def beamsplitter(name: str, R=0.5, T=0.5, Rc=INF, alpha: float = 0.0) -> Component:
    p = _surface(R, T, Rc)
    p["alpha"] = alpha
    p["plane"] = "xz"
    return Component(name, "beamsplitter", ("p1", "p2", "p3", "p4"), frozen_map(p))


def space(name: str, a: str, b: str, L: float = 0.0, nr: float = 1.0):
    """A space from port ``a`` ('comp.pN') to port ``b``."""
    ca, pa = a.split(".")
    cb, pb = b.split(".")
    comp = Component(name, "space", (), frozen_map({"portA": a, "portB": b, "L": L, "nr": nr}))
    return comp, Link(name, (ca, pa), (cb, pb))


def gauss(name: str, node: str, qx: complex, qy: complex | None = None, priority=0.0):
    return GaussSource(name, node, complex(qx), complex(qx if qy is None else qy), priority)


def cavity(name: str, source: str, via: str | None = None, priority=0.0):
    return CavitySource(name, source, via, priority)


def build(items, gausses=(), cavities=(), lambda0=1064e-9, symmetric=True) -> Model:
    """A Model from components and (space, link) pairs in declaration order."""
    comps = {}
    links = []
    for it in items:
        if isinstance(it, tuple):
            comp, link = it
            comps[comp.name] = comp
            links.append(link)
        else:
            comps[it.name] = it
    return Model(
        components=frozen_map(comps),
        links=tuple(links),
        gauss=frozen_map({g.name: g for g in gausses}),
        cavities=frozen_map({c.name: c for c in cavities}),
        lambda0=lambda0,
        symmetric_trace=symmetric,
    )
