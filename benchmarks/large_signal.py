"""Fig. LargeSignal: convergence of the large-signal curves with the mode order, and the
cost per point.

    python benchmarks/large_signal.py [--orders 10 20 30] [--points 41]

Runs the two sweeps of configs/paper (large_signal_size.toml, large_signal_location.toml)
at each mode order and prints, per diode, the largest deviation from the highest order,
the small-signal slope next to eq. I's linear approximation (gamma of eqs. gammaBPD and
gammaQPD), and the time per point. This is the table of the README gallery.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from modesim.sweep.config import load_config, plan_job
from modesim.sweep.engine import evaluate
from modesim.sweep.executors import InProcessExecutor

PAPER = Path(__file__).resolve().parents[1] / "configs" / "paper"
SWEEPS = ("large_signal_size.toml", "large_signal_location.toml")
# eq. I: I = Im(gamma eps), eps = size - i location: dI/dsize = gamma0 at 45 deg and
# dI/dlocation = -gamma0 at 0 deg; gamma0 = -2/pi (QPD behind the x-focusing converter),
# -ln2 (BPD r'), -2/e (BPD r).
LINEAR = {"QPD": -2 / math.pi, "BPDp": -math.log(2), "BPDr": -2 / math.e}


def run(config_name: str, maxtem: int, points: int):
    cfg = load_config(PAPER / config_name)
    axis = cfg.axes[0]
    member = replace(axis.members[0], steps=points - 1)
    cfg = replace(cfg, maxtem=maxtem, axes=(replace(axis, members=(member,)),))
    job = plan_job(cfg, command="benchmarks/large_signal.py")
    t0 = time.perf_counter()
    result = evaluate(job, InProcessExecutor())
    return result, (time.perf_counter() - t0) / job.grid.size


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--orders", type=int, nargs="+", default=[10, 20, 30])
    ap.add_argument("--points", type=int, default=41)
    args = ap.parse_args()
    orders = sorted(args.orders)
    for name in SWEEPS:
        results = {}
        for n in orders:
            results[n], per_point = run(name, n, args.points)
            print(f"{name}: maxtem {n}: {per_point * 1e3:.1f} ms per point")
        top = results[orders[-1]]
        axis = top.axes[0]
        x = axis.values
        print(f"\n{name}: max |I(maxtem) - I({orders[-1]})| over {axis.name} in [{x[0]}, {x[-1]}]")
        print(f"  {'output':<16}" + "".join(f"{'maxtem ' + str(n):>14}" for n in orders[:-1]))
        for out in top.outputs:
            devs = [np.max(np.abs(results[n][out] - top[out])) for n in orders[:-1]]
            print(f"  {out:<16}" + "".join(f"{d:>14.2e}" for d in devs))
        print(f"\n  small-signal slope (maxtem {orders[-1]}) against eq. I:")
        mid = len(x) // 2
        for out in top.outputs:
            y = top[out]
            slope = (y[mid + 1] - y[mid - 1]) / (x[mid + 1] - x[mid - 1])
            kind = out.split("0")[0].split("45")[0]
            expected = LINEAR[kind] * (1 if "size" in name else -1)
            step = x[1] - x[0]
            print(f"  {out:<16} {slope:>10.5f}   eq. I: {expected:>10.5f}   (step {step:.3g})")
        print()


if __name__ == "__main__":
    main()
