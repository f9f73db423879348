"""A simulation: one model evaluated at many parameter points.

:class:`Simulation` ties the stages together for each point: overrides -> model ->
beam trace -> frequency plan -> scattering operators -> block solve -> detector outputs.
What does not change between points is kept: the state-graph structure (SCCs) per
topology, coupling matrices per (q, q', tilt), detector beat matrices per beam.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from modesim.detectors import outputs as det_outputs
from modesim.errors import ModesimError
from modesim.modal.frequencies import modulator_coefficients, plan_frequencies
from modesim.modal.modes import make_modes
from modesim.modal.scattering import EdgeOperator, edge_operator
from modesim.modal.solver import Fields, Structure, build_structure, laser_vector, solve
from modesim.model.core import Model, ModeSelection
from modesim.trace.network import OpticalNetwork, build_network
from modesim.trace.tracer import BeamTrace, trace_beam


@dataclass(frozen=True)
class OutputSpec:
    """One output of a simulation (see docs/results.md)."""

    name: str
    detector: str
    kind: str
    node: str | None
    units: str
    dtype: str
    shape: tuple[int, ...] = ()
    attrs: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class PointState:
    """Everything computed for one parameter point (for inspection and detectors)."""

    model: Model
    trace: BeamTrace | None
    network: OpticalNetwork
    offsets: np.ndarray
    modes: np.ndarray
    fields: Fields


class Simulation:
    """Evaluate the outputs of ``model`` at parameter points.

    ``maxtem`` overrides the layout's ``modes(...)`` with all modes n + m <= maxtem.
    A model with no ``modes`` command (and no maxtem) is plane-wave: HG00 only, no beam
    trace needed for the fields.
    """

    def __init__(self, model: Model, maxtem: int | None = None) -> None:
        self.model = model
        selection = model.modes
        if maxtem is not None:
            if int(maxtem) < 0 or int(maxtem) > 100:
                raise ModesimError.at(
                    f"maxtem must be between 0 and 100, got {maxtem}",
                    None,
                    "use e.g. --maxtem 20",
                )
            selection = ModeSelection(kind="maxtem", maxtem=int(maxtem))
        self.modal = selection.kind != "off"
        self.modes = make_modes(selection) if self.modal else np.array([[0, 0]])
        self.parity = np.where(self.modes[:, 0] % 2 == 1, -1.0, 1.0)
        self._structures: dict[tuple, Structure] = {}
        self.detectors = det_outputs.DetectorSet(model, self.modes)
        self.outputs: tuple[OutputSpec, ...] = tuple(
            OutputSpec(**spec) for spec in self.detectors.specs()
        )
        self.trace_nodes: tuple[str, ...] = self.detectors.nodes()

    # ----------------------------------------------------------------- per point
    def state(self, overrides: Mapping[str, Any] | None = None) -> PointState:
        """Solve the fields at one point (overrides: target -> value)."""
        model = self.model.with_overrides(dict(overrides or {}))
        needs_trace = self.modal or self.detectors.needs_trace
        trace = trace_beam(model) if needs_trace and (model.gauss or model.cavities) else None
        if self.modal and trace is None:
            raise ModesimError.at(
                "higher-order modes need a beam: the layout has modes(...) but no gauss or "
                "cavity to trace from",
                None,
                "add `gauss NAME NODE w0=... z=...` or a `cavity`",
            )
        network = trace.network if trace is not None else build_network(model)
        plan = plan_frequencies(model)
        modal_trace = trace if self.modal else None

        key = (
            network.nodes,
            tuple((e.source, e.target) for e in network.edges),
            plan.structure_key(),
        )
        structure = self._structures.get(key)
        lasers = {c.name: f"{c.name}.p1.o" for c in model.components.values() if c.kind == "laser"}
        is_mod = [model.components[e.owner].kind == "modulator" for e in network.edges]
        if structure is None:
            structure = build_structure(
                network.nodes,
                network.edges,
                is_mod,
                [e.owner if m else None for e, m in zip(network.edges, is_mod, strict=True)],
                plan,
                lasers,
            )
            self._structures[key] = structure

        ops: list[EdgeOperator] = [
            edge_operator(
                e,
                model.components[e.owner],
                modal_trace,
                self.modes,
                plan.offsets,
                model.lambda0,
                self.parity,
            )
            for e in network.edges
        ]
        mod_coeffs = {
            name: modulator_coefficients(model.components[name])
            for name in {link.name for link in plan.links}
        }
        factors = {li: mod_coeffs[link.name][link.k] for li, link in enumerate(plan.links)}

        tem: dict[str, dict[tuple[int, int], tuple[float, float]]] = {}
        for t in model.tem:
            tem.setdefault(t.laser, {})[(t.n, t.m)] = (float(t.factor), float(t.phase))
        sources = {}
        for name, node in lasers.items():
            comp = model.components[name]
            gouy = None
            if modal_trace is not None:
                qx, qy = modal_trace.qx[node], modal_trace.qy[node]
                gouy = (np.arctan2(qx.real, qx.imag), np.arctan2(qy.real, qy.imag))
            sources[name] = laser_vector(
                float(comp.params["P"]),
                float(comp.params["phase"]),
                self.modes,
                tem.get(name, {}),
                gouy,
            )
        fields = solve(structure, ops, factors, sources, len(self.modes))
        return PointState(model, trace, network, plan.offsets, self.modes, fields)

    def evaluate(self, overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """Every output at one point: name -> value (scalar or array)."""
        st = self.state(overrides)
        return self.detectors.evaluate(st)

    def compute(self, points: Sequence[Mapping[str, Any]]) -> dict[str, np.ndarray]:
        """Every output at each point: name -> array (len(points), *shape); plus
        ``trace/<node>/qx`` and ``trace/<node>/qy`` for the detector nodes."""
        out: dict[str, np.ndarray] = {}
        for spec in self.outputs:
            out[spec.name] = np.zeros((len(points), *spec.shape), dtype=spec.dtype)
        for node in self.trace_nodes:
            out[f"trace/{node}/qx"] = np.full(len(points), np.nan + 0j)
            out[f"trace/{node}/qy"] = np.full(len(points), np.nan + 0j)
        for i, p in enumerate(points):
            st = self.state(p)
            values = self.detectors.evaluate(st)
            for spec in self.outputs:
                out[spec.name][i] = values[spec.name]
            if st.trace is not None:
                for node in self.trace_nodes:
                    out[f"trace/{node}/qx"][i] = st.trace.qx[node]
                    out[f"trace/{node}/qy"][i] = st.trace.qy[node]
        return out
