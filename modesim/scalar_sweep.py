"""Sweeps that change only scalar amplitudes, evaluated for a whole chunk at once.

A chunk qualifies when every parameter its points set, and every parameter computed
from those, is an *amplitude parameter* of its component
(:attr:`ComponentType.amplitude_params
<modesim.components.base.ComponentType.amplitude_params>`: a mirror's or beamsplitter's
tuning, a laser's power and phase), a detector's number (a demodulation phase:
post-processing) or a ``var`` feeding only such parameters. Then the network, the beam
trace, the frequency plan, the mode couplings and the per-mode phases are those of the
chunk's first point, which is prepared as any point is (and so validated as any point
is); the other points differ in the scalar amplitudes of the couplings of the swept
components and in the lasers' vectors. Those are evaluated as arrays over the points and
the network equations are solved together (:func:`modesim.modal.batch.solve_batch`).

Each point's values are still evaluated and checked one by one (the parameter
expressions and their type and range checks are the builder's); a point that fails its
checks sends the whole chunk back to the point-by-point path, which reports it exactly
as a single run would.
"""

from __future__ import annotations

from collections import ChainMap
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from modesim.constants import C_LIGHT
from modesim.modal.batch import solve_batch
from modesim.model.program import Program, evaluate_slot
from modesim.model.values import BadValue, coerce_value
from modesim.point import Prepared

__all__ = ["PointColumns", "ScalarSweep", "plan_scalar_sweep"]


class PointColumns(Sequence[Mapping[str, Any]]):
    """The points of a chunk kept as columns (target -> (P,) values): a sequence of
    mappings target -> value, one per point, made only when a point is asked for; the
    batched path reads :attr:`columns` whole."""

    def __init__(self, columns: Mapping[str, Sequence[Any]], n_points: int) -> None:
        self.columns = dict(columns)
        self._n = int(n_points)

    def __len__(self) -> int:
        return self._n

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Sequence) and not isinstance(other, str):
            return len(other) == self._n and all(a == b for a, b in zip(self, other, strict=False))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]  # mutable-looking, like a list

    def __repr__(self) -> str:
        return f"PointColumns({self.columns!r}, {self._n})"

    def __getitem__(self, i: Any) -> Any:
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(self._n))]
        if not -self._n <= i < self._n:
            raise IndexError(i)
        return {k: v[i] for k, v in self.columns.items()}


def _columns(
    points: Sequence[Mapping[str, Any]],
) -> tuple[tuple[str, ...], dict[str, list[Any]]] | None:
    """(targets, target -> values over the points) when every point sets the same
    targets, else None."""
    if isinstance(points, PointColumns):
        return tuple(points.columns), {k: list(v) for k, v in points.columns.items()}
    targets = tuple(points[0])
    if any(tuple(p) != targets for p in points):
        return None
    return targets, {t: [p[t] for p in points] for t in targets}


@dataclass(frozen=True)
class ScalarSweep:
    """What a chunk's points change: ``targets`` (as given) -> slot keys, the slots
    computed from them in evaluation order, and per component the amplitude
    parameters that vary."""

    targets: tuple[str, ...]
    keys: tuple[str, ...]
    derived: tuple[str, ...]
    params: Mapping[str, tuple[tuple[str, str], ...]]  # component -> ((param, slot key), ...)
    #: detector -> ((param, slot key), ...): post-processing only (a demodulation phase).
    detector_params: Mapping[str, tuple[tuple[str, str], ...]] = field(default_factory=dict)


def plan_scalar_sweep(program: Any, points: Sequence[Mapping[str, Any]]) -> ScalarSweep | None:
    """The plan of a chunk whose points change only amplitude parameters, or None."""
    if not isinstance(program, Program) or len(points) < 2:
        return None
    cols = _columns(points)
    if cols is None or not cols[0]:
        return None
    targets = cols[0]
    keys = []
    for t in targets:
        key = program.slot_key(str(t))
        if key is None:
            return None
        keys.append(key)
    affected = set(keys)
    stack = list(keys)
    while stack:
        for dep in program.dependents.get(stack.pop(), ()):
            if dep not in affected:
                affected.add(dep)
                stack.append(dep)
    params: dict[str, list[tuple[str, str]]] = {}
    detector_params: dict[str, list[tuple[str, str]]] = {}
    for key in affected:
        slot = program.slots[key]
        entry = program.structure.by_name.get(slot.owner)
        if entry is None or slot.param is None:
            return None
        category = entry.spec.category
        if category == "variable":
            continue
        if category == "detector" and slot.param.type == "real":
            # A detector's numbers (demodulation phase and frequency, segment geometry)
            # act after the solve: the fields are those of the first point.
            detector_params.setdefault(slot.owner, []).append((slot.param.name, key))
            continue
        if category != "component":
            return None
        from modesim.components import component_type

        if slot.param.name not in component_type(entry.spec.name).amplitude_params:
            return None
        params.setdefault(slot.owner, []).append((slot.param.name, key))
    derived = tuple(k for k in program.order if k in affected and k not in keys)
    return ScalarSweep(
        targets,
        tuple(keys),
        derived,
        {k: tuple(v) for k, v in params.items()},
        {k: tuple(v) for k, v in detector_params.items()},
    )


#: A real value's range check as an array predicate (the declarations' DOMAINS).
_DOMAIN_CHECKS = {
    "positive": lambda v: v > 0,
    "nonnegative": lambda v: v >= 0,
    "nonzero": lambda v: v != 0,
    "unit": lambda v: (v >= 0) & (v <= 1),
    "atleast1": lambda v: v >= 1,
}


def _real_column(program: Program, key: str, raw: Sequence[Any]) -> np.ndarray | None:
    """The values of a real parameter over the points as one array, when every one is a
    finite real number inside the parameter's domain (None otherwise)."""
    param = program.slots[key].param
    if param is None or param.type != "real":
        return None
    try:
        arr = np.asarray(raw)
    except (TypeError, ValueError):
        return None
    # Integers and floats only (not booleans, complex numbers, strings or objects).
    if arr.ndim != 1 or arr.dtype.kind not in "iuf":
        return None
    arr = arr.astype(float)
    if not np.all(np.isfinite(arr)):
        return None
    check = _DOMAIN_CHECKS.get(param.domain) if param.domain else None
    if check is not None and not np.all(check(arr)):
        return None
    return arr


def point_values(
    program: Program, plan: ScalarSweep, points: Sequence[Mapping[str, Any]]
) -> dict[str, np.ndarray] | None:
    """Every varying slot's value at every point, shape (P,), checked as the builder
    checks them; None when a point fails (the point-by-point path then reports it)."""
    if not plan.derived:
        # The swept values themselves: checked as whole columns.
        given = points.columns if isinstance(points, PointColumns) else None
        columns = {}
        for t, key in zip(plan.targets, plan.keys, strict=True):
            raw = given[t] if given is not None else [p[t] for p in points]
            col = _real_column(program, key, raw)
            if col is None:
                break
            columns[key] = col
        else:
            return columns
    out: dict[str, list[Any]] = {k: [] for k in (*plan.keys, *plan.derived)}
    for p in points:
        local: dict[str, Any] = {}
        for t, key in zip(plan.targets, plan.keys, strict=True):
            local[key] = p[t]
        values: ChainMap[str, Any] = ChainMap(local, program.values)  # type: ignore[arg-type]
        for key in plan.derived:
            if evaluate_slot(program.slots[key], values) is not None:  # type: ignore[arg-type]
                return None
        for key in out:
            slot = program.slots[key]
            try:
                v = values[key] if slot.param is None else coerce_value(values[key], slot.param)
            except BadValue:
                return None
            if isinstance(v, complex | tuple) or not np.isfinite(v):
                return None
            out[key].append(v)
    return {k: np.asarray(v, dtype=float) for k, v in out.items()}


def solve_scalar_sweep(
    pre: Prepared,
    plan: ScalarSweep,
    values: Mapping[str, np.ndarray],
    n_modes: int,
    unit_laser: Callable[[str], np.ndarray],
    cache: dict[Any, Any] | None = None,
) -> np.ndarray:
    """The amplitudes (P, n_reachable, N) of every point of the chunk, ``pre`` the
    prepared reference point (any point of the sweep), ``unit_laser(name)`` the vector a
    laser would emit at 1 W and phase 0, and ``cache`` what
    :func:`~modesim.modal.batch.solve_batch` keeps for it."""
    P = len(next(iter(values.values())))
    model = pre.model
    f0 = C_LIGHT / model.lambda0
    nr_at = pre.network.nr
    scalars: dict[int, np.ndarray] = {}
    sources: dict[str, np.ndarray] = dict(pre.sources)
    for name, varying in plan.params.items():
        comp = model.components[name]
        batch_params = dict(comp.params)
        for pname, key in varying:
            batch_params[pname] = values[key]
        ctype = comp.type
        emission = ctype.emission(batch_params)
        if emission is not None and name in pre.lasers:
            unit = unit_laser(name)
            amp = np.sqrt(np.asarray(emission.P, dtype=float)) * np.exp(
                1j * np.radians(np.asarray(emission.phase, dtype=float))
            )
            sources[name] = np.broadcast_to(amp, (P,))[:, None] * unit[None, :]
        for ei, e in enumerate(pre.network.edges):
            if e.owner != name:
                continue

            def nr(port: str, _c: str = name) -> float:
                return nr_at.get(f"{_c}.{port}.i", 1.0)

            s = ctype.amplitude(batch_params, e.coupling, pre.offsets, f0, nr)
            scalars[ei] = np.broadcast_to(s, (P, len(pre.offsets)))
    factors = {li: np.asarray(c) for li, c in pre.factors.items()}
    return solve_batch(pre.structure, pre.operators, scalars, factors, sources, n_modes, P, cache)
