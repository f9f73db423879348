"""One parameter point of a simulation, before and after its solve: the types the
simulation (:mod:`modesim.simulation`) and the batched sweeps
(:mod:`modesim.scalar_sweep`) share."""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from dataclasses import dataclass

import numpy as np

from modesim.modal.scattering import EdgeOperator
from modesim.modal.solver import Fields, Structure
from modesim.model.core import Model
from modesim.trace.network import OpticalNetwork
from modesim.trace.tracer import BeamTrace

__all__ = ["PointState", "Prepared"]


@dataclass(frozen=True)
class PointState:
    """Everything computed for one parameter point (for inspection and detectors)."""

    model: Model
    trace: BeamTrace | None
    network: OpticalNetwork
    offsets: np.ndarray
    modes: np.ndarray
    fields: Fields


@dataclass(frozen=True)
class Prepared:
    """One point up to its solve (see :meth:`Simulation.prepare`): ``sources`` are the
    vectors the lasers emit at their output nodes ``lasers``."""

    model: Model
    trace: BeamTrace | None
    network: OpticalNetwork
    offsets: np.ndarray
    structure: Structure
    operators: tuple[EdgeOperator, ...]
    serials: tuple[Hashable, ...]
    factors: Mapping[int, complex]
    sources: Mapping[str, np.ndarray]
    lasers: Mapping[str, str]
