"""The space: free propagation over length L (m) in a medium of index nr between two
other components' ports (the output node of each feeds the input node of the other).

ABCD [[1, L/nr], [0, 1]] on q/nr; amplitude exp(-2 pi i f L nr / c) at the frequency
offset f (the carrier's propagation phase is absorbed in the tunings, as in FINESSE 3);
the Gouy phase of the traced beam over the space is applied per mode by the modal
scattering.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from modesim.components.base import ComponentType, Coupling, PortIndex, readonly
from modesim.constants import C_LIGHT
from modesim.elements.spec import ElementSpec, ParamSpec
from modesim.optics import abcd


class Space(ComponentType):
    spec = ElementSpec(
        "space",
        "component",
        (
            ParamSpec("portA", "port", "", doc="First port (comp.port)."),
            ParamSpec("portB", "port", "", doc="Second port (comp.port)."),
            ParamSpec("L", "real", "m", 0.0, "Length.", domain="nonnegative"),
            ParamSpec("nr", "real", "", 1.0, "Index of refraction.", domain="positive"),
            ParamSpec(
                "user_gouy_x",
                "real",
                "deg",
                None,
                "Fixed Gouy phase (x) of the higher-order modes over the space, instead "
                "of the traced beam's (FINESSE 3; gouy detectors keep the traced one).",
            ),
            ParamSpec(
                "user_gouy_y",
                "real",
                "deg",
                None,
                "Fixed Gouy phase (y) of the higher-order modes over the space.",
            ),
        ),
        aliases=("s",),
        doc="Free propagation between two ports: the output node of each feeds the input "
        "node of the other.",
        reads=frozenset({"ports"}),
    )
    geometry_params = ("L", "nr")

    @property
    def is_space(self) -> bool:
        return True

    @staticmethod
    def length(params: Mapping[str, Any]) -> float:
        """The geometric length L (m)."""
        return float(params["L"])

    @staticmethod
    def index(params: Mapping[str, Any]) -> float:
        """The refractive index nr of the medium."""
        return float(params["nr"])

    @staticmethod
    def fixed_gouy(params: Mapping[str, Any]) -> tuple[float | None, float | None]:
        """The user's Gouy phases (rad) per plane (user_gouy_x, user_gouy_y, given in deg),
        None where the traced beam's apply."""
        out = []
        for key in ("user_gouy_x", "user_gouy_y"):
            v = params.get(key)
            out.append(None if v is None else math.radians(float(v)))
        return out[0], out[1]

    def optical_length(self, params: Mapping[str, Any]) -> float:
        """L nr (m): the length a cavity's free spectral range counts."""
        return self.length(params) * self.index(params)

    def abcd(
        self, params: Mapping[str, Any], coupling: Coupling, nr: PortIndex
    ) -> tuple[np.ndarray, np.ndarray, str | None]:
        m = readonly(abcd.space(self.length(params), self.index(params)))
        return m, m, None

    def amplitude(
        self,
        params: Mapping[str, Any],
        coupling: Coupling,
        offsets: np.ndarray,
        f0: float,
        nr: PortIndex,
    ) -> np.ndarray:
        return np.exp(-2j * math.pi * offsets * self.optical_length(params) / C_LIGHT)


TYPE = Space()
