"""Sweep benchmark: modesim against FINESSE 3 on the same layout, in the same run.

A 1 W laser, a 9 MHz EOM and a hemispherical cavity with a mismatched input beam;
outputs: reflected power, PDH I/Q and HOM amplitudes. The input waist size is swept
over 51 points at maxtem 2, 6, 10, 20, 30. Prints modesim's time per point, FINESSE 3's
(when importable), their ratio, and the deviation between the two at three of the
points: relative for outputs above 1e-6, absolute for all (outputs that vanish, such as
PDH on resonance at high maxtem, ~1e-17 W, carry ~1e-16 rounding error in both codes).
FINESSE 3.0.2 keeps stale fields in gauss sweeps, so its reference values come from one
fresh model per point; its timing from its own xaxis sweep.

    python benchmarks/cavity_sweep.py [--maxtem 2 6 10 20 30] [--points 51]

BLAS threads are limited to one (set before numpy is imported): for these matrix sizes
threads only contend.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from modesim.api import parse
from modesim.simulation import Simulation

LAYOUT = """
l L0 P=1
s s0 L0.p1 EOM.p1 L=0.1
mod EOM f=9M midx=0.3 order=1
s s1 EOM.p2 ITM.p1 L=0.5
m ITM R=0.99 T=0.01 Rc=inf
s sc ITM.p2 ETM.p1 L=1
m ETM R=0.999 T=0.001 Rc=2
cav FP ITM.p2.o
gauss gin EOM.p2.o w0={w0} z=-0.3
pd Pr ITM.p1.o
pd1 PDH_I ITM.p1.o f=9M phase=0
pd1 PDH_Q ITM.p1.o f=9M phase=90
ad a00 ITM.p1.o f=0 n=0 m=0
ad a20 ITM.p1.o f=0 n=2 m=0
ad a02 ITM.p1.o f=0 n=0 m=2
ad a20u ITM.p1.o f=9M n=2 m=0
ad a20l ITM.p1.o f=-9M n=2 m=0
"""
W0 = (0.5e-3, 0.7e-3)
NAMES = ("Pr", "PDH_I", "PDH_Q", "a00", "a20", "a02", "a20u", "a20l")


def time_modesim(maxtem: int, points: int) -> tuple[float, dict]:
    sim = Simulation(parse(LAYOUT.format(w0="0.6m")), maxtem=maxtem)
    pts = [{"gin.w0x": w, "gin.w0y": w} for w in np.linspace(*W0, points)]
    t0 = time.perf_counter()
    out = sim.compute(pts)
    return (time.perf_counter() - t0) / points, out


def time_finesse(finesse, maxtem: int, points: int) -> float:
    model = finesse.Model()
    model.parse(LAYOUT.format(w0="0.6m") + f"\nmodes(maxtem={maxtem})\n")
    model.parse(f"xaxis(gin.w0x, lin, {W0[0]}, {W0[1]}, {points - 1})")
    t0 = time.perf_counter()
    model.run()
    return (time.perf_counter() - t0) / points


def finesse_point(finesse, maxtem: int, w0: float) -> dict:
    model = finesse.Model()
    model.parse(LAYOUT.format(w0=w0) + f"\nmodes(maxtem={maxtem})\n")
    out = model.run()
    return {n: complex(out[n]) for n in NAMES}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maxtem", type=int, nargs="+", default=[2, 6, 10, 20, 30])
    ap.add_argument("--points", type=int, default=51)
    args = ap.parse_args()
    try:
        import finesse
    except ImportError:
        finesse = None
        print("finesse not importable: timing modesim only")
    cols = ("maxtem", "modes", "modesim ms/pt", "FINESSE ms/pt", "ratio", "rel dev", "abs dev")
    print(" ".join(f"{c:>13}" for c in cols))
    for mt in args.maxtem:
        t_ms, out = time_modesim(mt, args.points)
        row = [f"{mt:13d}", f"{(mt + 1) * (mt + 2) // 2:13d}", f"{t_ms * 1e3:13.3f}"]
        if finesse is not None:
            t_f = time_finesse(finesse, mt, args.points)
            ws = np.linspace(*W0, args.points)
            rel = absdev = 0.0
            for i in (0, args.points // 2, args.points - 1):
                ref = finesse_point(finesse, mt, ws[i])
                for n in NAMES:
                    d = abs(complex(out[n][i]) - ref[n])
                    absdev = max(absdev, d)
                    if abs(ref[n]) > 1e-6:
                        rel = max(rel, d / abs(ref[n]))
            row += [f"{t_f * 1e3:13.3f}", f"{t_f / t_ms:13.1f}", f"{rel:13.2e}", f"{absdev:13.2e}"]
        print(" ".join(row))


if __name__ == "__main__":
    main()
