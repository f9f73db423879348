"""A deterministic test double of :class:`modesim.simulation.Simulation` for testing
the sweep machinery (grids, chunks, executors, checkpoints, resume) in isolation.

:class:`AnalyticSimulation` computes known closed forms of the point's parameters
``a.x``, ``b.y`` and ``v`` (nominal values 1.0, 2.0, 0.5), so every stored number can
be checked exactly. It is not physics and is never used outside tests. The recipe is
picklable, so spawned worker processes can rebuild it; it can log every evaluated
point to a file (to prove that a resumed sweep does not recompute), sleep per chunk
(so that a test can interrupt a running sweep) and fail on purpose.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from modesim.detectors.base import OutputSpec
from modesim.errors import ModesimError
from modesim.results import Axis, AxisParam
from modesim.sweep.engine import SweepJob, job_meta
from modesim.sweep.grid import Grid

NOMINAL = {"a.x": 1.0, "b.y": 2.0, "v": 0.5}


# The double describes its outputs with the real OutputSpec.
Spec = OutputSpec


def expected(x: Any, y: Any, v: Any) -> dict[str, np.ndarray]:
    """The closed forms the double computes (arrays broadcast over points)."""
    x, y, v = np.broadcast_arrays(*(np.asarray(t, dtype=float) for t in (x, y, v)))
    return {
        "P": x**2 + y,
        "S.I": (x + 1j * y) * np.exp(1j * v),
        "S.Q": np.sin(x) * y - v,
        "F": np.stack([x + 0j, 1j * y, v * (1 + 1j)], axis=-1),
        "trace/n1/qx": -0.1 + 1j * x,
        "trace/n1/qy": 0.3 + 0.2j + 0 * x,
        "trace/n2/qx": 1.0 + 1j * y,
        "trace/n2/qy": 1.0 + 1j * y,
    }


class AnalyticSimulation:
    """Outputs P (pd, W), S.I (pd1, complex, f = 9 MHz), S.Q (pd1, phase 90 deg),
    F (fd, 3 values per point); trace nodes n1 and n2."""

    outputs = (
        Spec("P", "P", "pd", "m1.p1.o", "W", "float64"),
        Spec("S.I", "S", "pd1", "m1.p2.o", "W", "complex128", (), {"f": 9e6, "phase": None}),
        Spec("S.Q", "S", "pd1", "m1.p2.o", "W", "float64", (), {"f": 9e6, "phase": 90.0}),
        Spec("F", "F", "fd", "m1.p1.o", "sqrt(W)", "complex128", (3,), {"f": 0.0}),
    )
    trace_nodes = ("n1", "n2")

    def __init__(self, recipe: AnalyticRecipe) -> None:
        self.recipe = recipe
        self.calls = 0

    def compute(self, points: list[dict[str, float]]) -> dict[str, np.ndarray]:
        r = self.recipe
        self.calls += 1
        if r.fail_on_call is not None and self.calls >= r.fail_on_call:
            if r.fail_as_usage:
                raise ModesimError.at("bad value for a.x", suggestion="test double")
            raise RuntimeError("test double failed on purpose")
        if r.delay:
            time.sleep(r.delay)
        cols = {k: np.array([p.get(k, NOMINAL[k]) for p in points]) for k in NOMINAL}
        if r.log_path:
            with open(r.log_path, "a", encoding="utf-8") as f:
                for p in points:
                    f.write(json.dumps(p, sort_keys=True) + "\n")
        return expected(cols["a.x"], cols["b.y"], cols["v"])


@dataclass(frozen=True)
class AnalyticRecipe:
    """Builds an :class:`AnalyticSimulation` (picklable for worker processes)."""

    delay: float = 0.0
    log_path: str | None = None
    fail_on_call: int | None = None
    fail_as_usage: bool = False
    fail_on_build: bool = False

    def build(self) -> AnalyticSimulation:
        if self.fail_on_build:
            raise ModesimError.at("layout is broken", suggestion="test double")
        return AnalyticSimulation(self)


def axis(param: str, values: Any, units: str = "", scale: str = "lin", name: str | None = None):
    return Axis(name or param, (AxisParam(param, values, units, scale),))


def make_job(axes: tuple[Axis, ...], chunk_size: int = 4, **recipe: Any) -> SweepJob:
    """A job over ``axes`` computed by the analytic double."""
    meta = job_meta(
        layout="# analytic test double\n",
        layout_path="double.kat",
        maxtem=0,
        lambda0=1064e-9,
        overrides={"v": 0.5},
        command="pytest",
    )
    return SweepJob(
        recipe=AnalyticRecipe(**recipe),
        grid=Grid(axes),
        chunk_size=chunk_size,
        meta=meta,
        config="# config text\n",
        config_path="double.toml",
    )


def standard_axes() -> tuple[Axis, ...]:
    """A 2-D grid: a.x (5 values, outer) x b.y (4 values, inner) = 20 points."""
    return (
        axis("a.x", np.linspace(-1.0, 1.0, 5), "m"),
        axis("b.y", [0.5, 1.0, 2.0, 4.0], "W", "log"),
    )
