"""A simulation: one model evaluated at many parameter points.

:class:`Simulation` ties the stages together for each point: overrides -> model ->
beam trace -> frequency plan -> scattering operators -> block solve -> detector outputs.
What does not change between points is kept: the state-graph structure (SCCs) per
topology, coupling matrices per (q, q', tilt), detector beat matrices per beam.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from modesim.detectors import outputs as det_outputs
from modesim.errors import ModesimError
from modesim.modal.frequencies import plan_frequencies
from modesim.modal.modes import make_modes
from modesim.modal.scattering import EdgeOperator, edge_operator
from modesim.modal.solver import Fields, Structure, build_structure, laser_vector, solve
from modesim.model.core import Model, ModeSelection
from modesim.trace.network import OpticalNetwork, build_network
from modesim.trace.tracer import BeamTrace, trace_beam


@dataclass(frozen=True)
class OutputSpec:
    """One output of a simulation (see README.md, "The result file")."""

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
        modelled = {(int(n), int(m)) for n, m in self.modes}
        for t in model.tem:
            if (t.n, t.m) not in modelled and t.factor:
                # FINESSE 3 drops such content too (and shares P among the rest); say so.
                warnings.warn(
                    f"tem({t.laser}, {t.n}, {t.m}, ...): mode HG{t.n}{t.m} is not modelled "
                    f"and is left out of the laser's output; raise maxtem to include it",
                    stacklevel=2,
                )
        self._structures: dict[tuple, Structure] = {}
        # Caches of what does not change between sweep points (see the methods).
        self._trace_cache: tuple[tuple, BeamTrace] | None = None
        self._network_cache: tuple[tuple, OpticalNetwork] | None = None
        self._op_cache: dict[tuple, tuple[int, EdgeOperator]] = {}
        self._serial = 0
        self._fields_cache: tuple[tuple, Fields] | None = None
        self._factor_cache: dict[tuple, Any] = {}
        #: How often each stage actually ran (traces, operators, solves, block
        #: factorisations): what the caches saved is visible here.
        self.stats: dict[str, int] = {"traces": 0, "operators": 0, "solves": 0, "factorisations": 0}
        self.detectors = det_outputs.DetectorSet(model, self.modes)
        self.outputs: tuple[OutputSpec, ...] = tuple(
            OutputSpec(**spec) for spec in self.detectors.specs()
        )
        self.trace_nodes: tuple[str, ...] = self.detectors.nodes()

    # ----------------------------------------------------------------- per point
    def _trace(self, model: Model, network: OpticalNetwork) -> BeamTrace:
        """The beam trace, reused while nothing it depends on changes: the ABCD matrices
        and indices of every edge, the gauss beams, the cavities and, for the cavity
        properties, the mirrors' R, T, L."""
        key = (
            tuple(
                (
                    e.source,
                    e.target,
                    e.abcd_x.tobytes(),
                    e.abcd_y.tobytes(),
                    e.nr_source,
                    e.nr_target,
                    e.length,
                )
                for e in network.edges
            ),
            tuple((g.name, g.node, g.qx, g.qy, g.priority) for g in model.gauss.values()),
            tuple((c.name, c.source, c.via, c.priority) for c in model.cavities.values()),
            tuple(
                (c.name, *(c.params.get(k) for k in c.type.loss_params))
                for c in model.components.values()
                if c.type.loss_params
            ),
            model.symmetric_trace,
            model.lambda0,
        )
        if self._trace_cache is not None and self._trace_cache[0] == key:
            return self._trace_cache[1]
        trace = trace_beam(model, network)
        self.stats["traces"] += 1
        self._trace_cache = (key, trace)
        return trace

    def _operator(
        self, index, edge, model, trace, offsets, params_key, nr_at
    ) -> tuple[int, EdgeOperator]:
        """The operator of one edge with a serial number, reused while its inputs (the
        owner's parameters, the beams at both ends, the frequencies) are unchanged."""
        comp = model.components[edge.owner]
        beams = None
        if trace is not None:
            beams = (
                trace.qx[edge.source],
                trace.qy[edge.source],
                trace.qx[edge.target],
                trace.qy[edge.target],
            )
        key = (
            index,
            edge.source,
            edge.target,
            edge.abcd_x.tobytes(),
            edge.abcd_y.tobytes(),
            params_key,
            # The indices on every side of the owner (tilt factors and, on a surface
            # between media, the tuning depend on them).
            tuple(nr_at.get(comp.node(p, "i"), 1.0) for p in comp.ports),
            beams,
            offsets.tobytes(),
            model.lambda0,
        )
        hit = self._op_cache.get(key)
        if hit is None:
            if len(self._op_cache) > 20000:
                self._op_cache.clear()
            op = edge_operator(
                edge, comp, trace, self.modes, offsets, model.lambda0, self.parity, nr_at
            )
            self._serial += 1
            self.stats["operators"] += 1
            hit = self._op_cache[key] = (self._serial, op)
        return hit

    def _network(self, model: Model, params_keys: Mapping[str, tuple]) -> OpticalNetwork:
        """The optical network (nodes, edges, ABCD matrices), reused while no component
        parameter changes (it depends on nothing else)."""
        key = tuple(params_keys.items())
        if self._network_cache is not None and self._network_cache[0] == key:
            return self._network_cache[1]
        network = build_network(model)
        self._network_cache = (key, network)
        return network

    def state(self, overrides: Mapping[str, Any] | None = None) -> PointState:
        """Solve the fields at one point (overrides: target -> value)."""
        model = self.model.with_overrides(dict(overrides or {}))
        # The owner's parameter values, as a hashable key, once per component.
        params_keys = {
            name: tuple((k, repr(v)) for k, v in comp.params.items())
            for name, comp in model.components.items()
        }
        network = self._network(model, params_keys)
        needs_trace = self.modal or self.detectors.needs_trace
        trace = None
        if model.gauss or model.cavities:
            if needs_trace:
                trace = self._trace(model, network)
            else:
                # A plane-wave model needs no beam; it is traced only so that the
                # results can record q at the detectors. A beam that cannot be traced
                # (e.g. an unstable cavity) is then left out (NaN), not an error.
                try:
                    trace = self._trace(model, network)
                except ModesimError:
                    trace = None
        if self.modal and trace is None:
            raise ModesimError.at(
                "higher-order modes need a beam: the layout has modes(...) but no gauss or "
                "cavity to trace from",
                None,
                "add `gauss NAME NODE w0=... z=...` or a `cavity`",
            )
        if trace is not None:
            network = trace.network
        plan = plan_frequencies(model)
        modal_trace = trace if self.modal else None

        key = (
            network.nodes,
            tuple((e.source, e.target) for e in network.edges),
            plan.structure_key(),
        )
        structure = self._structures.get(key)
        emitters = model.emitters()
        mods = model.modulations()
        lasers = {name: model.components[name].node(em.port, "o") for name, em in emitters.items()}
        if structure is None:
            is_mod = [e.owner in mods for e in network.edges]
            structure = build_structure(
                network.nodes,
                network.edges,
                is_mod,
                [e.owner if m else None for e, m in zip(network.edges, is_mod, strict=True)],
                plan,
                lasers,
            )
            self._structures[key] = structure

        numbered = [
            self._operator(i, e, model, modal_trace, plan.offsets, params_keys[e.owner], network.nr)
            for i, e in enumerate(network.edges)
        ]
        serials = tuple(n for n, _ in numbered)
        ops: list[EdgeOperator] = [op for _, op in numbered]
        factors = {li: mods[link.name].coefficients[link.k] for li, link in enumerate(plan.links)}

        tem: dict[str, dict[tuple[int, int], tuple[float, float]]] = {}
        for t in model.tem:
            tem.setdefault(t.laser, {})[(t.n, t.m)] = (float(t.factor), float(t.phase))
        fields_in = {}
        for name, node in lasers.items():
            em = emitters[name]
            gouy = None
            if modal_trace is not None:
                qx, qy = modal_trace.qx[node], modal_trace.qy[node]
                gouy = (np.arctan2(qx.real, qx.imag), np.arctan2(qy.real, qy.imag))
            fields_in[name] = laser_vector(
                em.P,
                em.phase,
                self.modes,
                tem.get(name, {}),
                gouy,
            )
        # A point whose optics equal the previous one's (e.g. only a demodulation phase
        # changed) reuses the fields: detectors are post-processing.
        fkey = (
            id(structure),
            serials,
            tuple(factors.values()),
            tuple((n, v.tobytes()) for n, v in fields_in.items()),
        )
        if self._fields_cache is not None and self._fields_cache[0] == fkey:
            fields = self._fields_cache[1]
        else:
            n_factors = len(self._factor_cache)
            fields = solve(
                structure, ops, factors, fields_in, len(self.modes), serials, self._factor_cache
            )
            self.stats["solves"] += 1
            self.stats["factorisations"] += max(0, len(self._factor_cache) - n_factors)
            self._fields_cache = (fkey, fields)
        return PointState(model, trace, network, plan.offsets, self.modes, fields)

    def evaluate(self, overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """Every output at one point: name -> value (scalar or array)."""
        st = self.state(overrides)
        return self.detectors.evaluate(st)

    def compute(self, points: Sequence[Mapping[str, Any]]) -> dict[str, np.ndarray]:
        """Every output at each point: name -> array (len(points), *shape); plus
        ``trace/<node>/qx`` and ``trace/<node>/qy`` for the detector nodes. The points
        are solved one by one (reusing what they share); the detectors' quadratic forms
        are then evaluated for all points at once."""
        records = []
        qs = {node: np.full((len(points), 2), np.nan + 0j) for node in self.trace_nodes}
        for i, p in enumerate(points):
            st = self.state(p)
            records.append(self.detectors.collect(st))
            if st.trace is not None:
                for node in self.trace_nodes:
                    qs[node][i] = (st.trace.qx[node], st.trace.qy[node])
        out = self.detectors.finish(records)
        for node, q in qs.items():
            out[f"trace/{node}/qx"] = q[:, 0].copy()
            out[f"trace/{node}/qy"] = q[:, 1].copy()
        return out
