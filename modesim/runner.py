"""Running a model's analysis: the Python API behind ``modesim run`` (``Model.run``
delegates here).

:func:`run_model` runs the layout's ``noxaxis`` (one point), ``xaxis``, ``x2axis`` or
``x3axis`` as FINESSE 3 does (steps N gives N + 1 points, lin or log, ``relative``
adds the nominal value), evaluating the points in chunks through
:meth:`modesim.simulation.Simulation.compute`, and returns a
:class:`~modesim.results.Result`; nothing is written until
:meth:`Result.to_hdf5 <modesim.results.Result.to_hdf5>` is called.
"""

from __future__ import annotations

import shlex
import sys
from collections.abc import Mapping
from typing import Any

from modesim.results import Result
from modesim.sweep.axes import axes_from_analysis
from modesim.sweep.engine import SweepJob, evaluate, job_meta
from modesim.sweep.executors import Executor, InProcessExecutor, ModelRecipe
from modesim.sweep.grid import Grid, default_chunk_size
from modesim.sweep.progress import Progress


def effective_maxtem(model: Any, maxtem: int | None) -> int:
    """The mode order a run uses: ``maxtem`` if given, else the layout's
    ``modes(maxtem=...)`` bound (0 for plane-wave layouts)."""
    return int(maxtem) if maxtem is not None else int(model.modes.maxtem)


def run_model(
    model: Any,
    maxtem: int | None = None,
    overrides: Mapping[str, Any] | None = None,
    progress: Progress | None = None,
    *,
    command: str | None = None,
    chunk_size: int | None = None,
    executor: Executor | None = None,
) -> Result:
    """Run ``model``'s analysis and return its :class:`~modesim.results.Result`.

    ``maxtem`` overrides the layout's mode order; ``overrides`` maps parameter targets
    (``'ITM.Rc'``, ``'g1.w0'``, a ``var`` name) to values applied before the analysis
    (a relative axis sweeps around the overridden value); ``progress(done, total)`` is
    called as points finish; ``command`` is recorded as the file's command line
    (default: this process's ``sys.argv``).
    """
    overrides = dict(overrides or {})
    if overrides:
        model = model.with_overrides(overrides)
    grid = Grid(axes_from_analysis(model))
    meta = job_meta(
        layout=model.source_text,
        layout_path=model.source_file,
        maxtem=effective_maxtem(model, maxtem),
        lambda0=float(model.lambda0),
        overrides=overrides,
        command=command if command is not None else shlex.join(sys.argv),
    )
    job = SweepJob(
        recipe=ModelRecipe(model, maxtem),
        grid=grid,
        chunk_size=chunk_size or default_chunk_size(grid.size),
        meta=meta,
    )
    return evaluate(job, executor or InProcessExecutor(), progress=progress)
