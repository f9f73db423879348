"""Nothing: an empty point joining two spaces (a place to put detectors); the identity on
both pass-through couplings."""

from __future__ import annotations

from modesim.components.base import ComponentType, Coupling
from modesim.elements.spec import ElementSpec


class Nothing(ComponentType):
    spec = ElementSpec(
        "nothing",
        "component",
        (),
        ports=("p1", "p2"),
        doc="An empty point joining two spaces (a place to put detectors).",
    )
    couplings = (Coupling("p1", "p2", "pass"), Coupling("p2", "p1", "pass"))


TYPE = Nothing()
