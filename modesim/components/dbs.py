"""The directional beamsplitter (an ideal circulator): p1 -> p3, p3 -> p4, p4 -> p2 and
p2 -> p1, each the identity; used for pick-offs (e.g. the reflection of a cavity)."""

from __future__ import annotations

from modesim.components.base import ComponentType, Coupling
from modesim.elements.spec import ElementSpec


class DirectionalBeamsplitter(ComponentType):
    spec = ElementSpec(
        "dbs",
        "component",
        (),
        aliases=("directional_beamsplitter",),
        ports=("p1", "p2", "p3", "p4"),
        doc="A directional beamsplitter (circulator): p1 -> p3, p3 -> p4, p4 -> p2, "
        "p2 -> p1; used for pick-offs.",
    )
    couplings = (
        Coupling("p1", "p3", "pass"),
        Coupling("p3", "p4", "pass"),
        Coupling("p4", "p2", "pass"),
        Coupling("p2", "p1", "pass"),
    )


TYPE = DirectionalBeamsplitter()
