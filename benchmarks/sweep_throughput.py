"""Sweep throughput: points per second in memory, into a checkpointed sweep file, and
with 1 and 2 local worker processes.

    python benchmarks/sweep_throughput.py [--points N] [--maxtem N] [--chunk N]

The layout is a Fabry-Perot cavity with a mismatched input beam and a demodulated
photodiode in reflection; the sweep moves the end-mirror tuning (which changes the
fields but not the beam) and the input waist (which changes the beam and the
mode-mismatch couplings), so both the cheap and the expensive paths are exercised.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from modesim.api import parse
from modesim.results import Axis, AxisParam
from modesim.sweep.engine import SweepJob, evaluate, job_meta, run_job
from modesim.sweep.executors import InProcessExecutor, LayoutRecipe, LocalProcessExecutor
from modesim.sweep.grid import Grid

LAYOUT = """\
l laser P=1
mod eom f=9M midx=0.1
s s0 laser.p1 eom.p1 L=0.1
s s1 eom.p2 ITM.p1 L=1
m ITM R=0.99 T=0.01 Rc=-2.5
s cav ITM.p2 ETM.p1 L=1
m ETM R=0.999 T=0.001 Rc=2.5
cav fp ITM.p2.o
gauss g1 laser.p1.o w0=0.6m z=-0.5
pd P_refl ITM.p1.o
pd1 I_refl ITM.p1.o f=9M phase=0
modes(maxtem={maxtem})
"""


def job(n_points: int, maxtem: int, chunk: int, tune_only: bool) -> SweepJob:
    text = LAYOUT.format(maxtem=maxtem)
    model = parse(text, "benchmark.kat")
    n_phi = n_points if tune_only else max(1, n_points // 4)
    axes = [Axis("ETM.phi", (AxisParam("ETM.phi", np.linspace(-1.0, 1.0, n_phi), "deg"),))]
    if not tune_only:
        axes.insert(0, Axis("g1.w0", (AxisParam("g1.w0", np.linspace(0.5e-3, 0.7e-3, 4), "m"),)))
    meta = job_meta(text, "benchmark.kat", maxtem, model.lambda0, {}, "benchmark")
    return SweepJob(LayoutRecipe(text, "benchmark.kat"), Grid(tuple(axes)), chunk, meta)


def timed(label: str, fn, n: int) -> float:
    t0 = time.perf_counter()
    fn()
    dt = time.perf_counter() - t0
    print(f"  {label:<34} {dt:7.2f} s   {n / dt:9.1f} points/s")
    return dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=400)
    ap.add_argument("--maxtem", type=int, default=4)
    ap.add_argument("--chunk", type=int, default=25)
    args = ap.parse_args()
    for tune_only in (True, False):
        j = job(args.points, args.maxtem, args.chunk, tune_only)
        n = j.grid.size
        what = "ETM.phi only" if tune_only else "g1.w0 x ETM.phi"
        print(f"{what}: {n} points, maxtem {args.maxtem}, chunks of {args.chunk}")
        timed("in process, in memory", lambda j=j: evaluate(j, InProcessExecutor()), n)
        with tempfile.TemporaryDirectory() as d:
            out = Path(d) / "bench.h5"
            timed(
                "in process, checkpointed file",
                lambda j=j, out=out: run_job(j, out, executor=InProcessExecutor()),
                n,
            )
        for workers in (1, 2):
            label = f"{workers} worker process{'es' if workers > 1 else ''}"
            with LocalProcessExecutor(workers) as ex:
                t0 = time.perf_counter()
                ex.start(j.recipe, j.grid, j.keep)
                print(f"  {label + ' start-up':<34} {time.perf_counter() - t0:7.2f} s")
                chunks = j.grid.chunks(j.chunk_size)
                timed(f"{label}, evaluation", lambda ex=ex, c=chunks: list(ex.run(c)), n)


if __name__ == "__main__":
    main()
