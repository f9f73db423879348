"""The thin lens: focal length f (m, positive focusing), ABCD [[1, 0], [-1/f, 1]] in
both planes on the pass-through couplings p1 -> p2 and p2 -> p1; amplitude 1."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from modesim.components.base import ComponentType, Coupling, PortIndex, readonly
from modesim.elements.spec import ElementSpec, ParamSpec
from modesim.optics import abcd

INF = float("inf")


class Lens(ComponentType):
    spec = ElementSpec(
        "lens",
        "component",
        (ParamSpec("f", "real", "m", INF, "Focal length (inf: no lens).", domain="nonzero"),),
        ports=("p1", "p2"),
        doc="A thin lens, ABCD [[1, 0], [-1/f, 1]] in both planes.",
    )
    couplings = (Coupling("p1", "p2", "pass"), Coupling("p2", "p1", "pass"))
    geometry_params = ("f",)

    def abcd(
        self, params: Mapping[str, Any], coupling: Coupling, nr: PortIndex
    ) -> tuple[np.ndarray, np.ndarray, str | None]:
        m = readonly(abcd.lens(float(params["f"])))
        return m, m, None


TYPE = Lens()
