"""The isolator: light passes p1 -> p2 unchanged and p2 -> p1 suppressed by S dB in power.

Amplitudes (FINESSE 3.0.2's ``isolator NAME S``): 1 forward and -10^(-S/20) backward.
The sign of the backward amplitude is FINESSE 3.0.2's (measured: the field leaving p1 is
-10^(-S/20) times the field entering p2, at every S and mode order); physically the
phase of an isolator's leakage is a property of the device that S does not fix, so
modesim takes FINESSE's to give its numbers (docs/conventions.md). Both couplings are
transmissions through a thin element (identity ABCD, the index of each side as the
attached spaces give it).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from modesim.components.base import ComponentType, Coupling, PortIndex
from modesim.elements.spec import ElementSpec, ParamSpec


class Isolator(ComponentType):
    spec = ElementSpec(
        "isolator",
        "component",
        (ParamSpec("S", "real", "dB", 0.0, "Power suppression from p2 to p1."),),
        aliases=("isol",),
        ports=("p1", "p2"),
        doc="An optical isolator: p1 -> p2 unchanged, p2 -> p1 suppressed by S dB in power "
        "(amplitude 10^(-S/20)).",
    )
    couplings = (Coupling("p1", "p2", "transmission"), Coupling("p2", "p1", "transmission"))
    loss_params = ("S",)

    @staticmethod
    def _factor(params: Mapping[str, Any], coupling: Coupling) -> float:
        """The amplitude of ``coupling``: 1 forward, -10^(-S/20) backward."""
        return 1.0 if coupling.source == "p1" else -(10.0 ** (-float(params["S"]) / 20.0))

    def amplitude(
        self,
        params: Mapping[str, Any],
        coupling: Coupling,
        offsets: np.ndarray,
        f0: float,
        nr: PortIndex,
    ) -> np.ndarray:
        return np.full(len(offsets), self._factor(params, coupling), dtype=complex)

    def power_factor(self, params: Mapping[str, Any], coupling: Coupling) -> float:
        return self._factor(params, coupling) ** 2


TYPE = Isolator()
