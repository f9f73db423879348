"""The astigmatic thin lens (e.g. a cylindrical lens): focal lengths fx and fy (m) per
plane, ABCD [[1, 0], [-1/fx, 1]] in x and [[1, 0], [-1/fy, 1]] in y; amplitude 1."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from modesim.components.base import ComponentType, Coupling, PortIndex, readonly
from modesim.elements.spec import ElementSpec, ParamSpec
from modesim.optics import abcd

INF = float("inf")


class AstigmaticLens(ComponentType):
    spec = ElementSpec(
        "alens",
        "component",
        (
            ParamSpec(
                "fx",
                "real",
                "m",
                INF,
                "Focal length in the x (tangential) plane.",
                domain="nonzero",
            ),
            ParamSpec(
                "fy", "real", "m", INF, "Focal length in the y (sagittal) plane.", domain="nonzero"
            ),
        ),
        ports=("p1", "p2"),
        doc="An astigmatic (e.g. cylindrical) thin lens with separate focal lengths per plane.",
    )
    couplings = (Coupling("p1", "p2", "pass"), Coupling("p2", "p1", "pass"))
    geometry_params = ("fx", "fy")

    def abcd(
        self, params: Mapping[str, Any], coupling: Coupling, nr: PortIndex
    ) -> tuple[np.ndarray, np.ndarray, str | None]:
        return (
            readonly(abcd.lens(float(params["fx"]))),
            readonly(abcd.lens(float(params["fy"]))),
            None,
        )


TYPE = AstigmaticLens()
