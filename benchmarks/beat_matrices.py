"""Benchmark of the segmented-photodiode beat matrices against a brute-force baseline.

For maxtem 20 and 40 (231 and 861 modes) and an astigmatic beam (wy = 1.3 wx), times
building every beat matrix of a detector with modesim.detectors.segmented.beat_matrices
(cache cleared before each run, so nothing is reused between runs except Gauss-Legendre
rules), for

* qpd angle=0 (separable, closed form), qpd angle=45, qpd angle=30 gap=0.1w radius=2.5w,
* bpd default (r = w/sqrt2, 3 ring segments), bpd r=0.5w outer=4 radius=3w,
* pd pdtype=xsplit,

and, in the same run, the brute-force baseline: a dense Cartesian midpoint grid (``--grid``
points per axis over the beam's support) with the segment indicator as weight,
K_s = F diag(w_s) F^T. It prints both times, the ratio, and the largest deviation of the
baseline from modesim (the baseline's own edge error: a midpoint rule on a discontinuous
weight converges only like 1/grid). At maxtem 40 the baseline is timed on the first
segment only and scaled by the number of segments (``--full`` times them all).

    python benchmarks/beat_matrices.py [--maxtem 20 40] [--grid 400] [--repeat 3] [--full]

BLAS threads are limited to one (set before numpy is imported, override by setting
OPENBLAS_NUM_THREADS): the products here are a few hundred rows wide, and on a shared
machine extra threads mostly contend (2-5x slower under load).
"""

from __future__ import annotations

import argparse
import math
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from modesim.detectors import segmented
from modesim.detectors.segmented import (
    BPDGeometry,
    QPDGeometry,
    SplitGeometry,
    beat_matrices,
)
from modesim.detectors.segments import tail_cutoff
from modesim.optics.hermite import hermite_functions

WX, WY = 1.0e-3, 1.3e-3


def modes_of(maxtem: int) -> list[tuple[int, int]]:
    return [(n - m, m) for n in range(maxtem + 1) for m in range(n + 1)]


def detectors() -> list[tuple[str, object]]:
    w = math.sqrt(WX * WY)
    return [
        ("qpd angle=0", QPDGeometry()),
        ("qpd angle=45", QPDGeometry(angle=45.0)),
        ("qpd angle=30 gap radius", QPDGeometry(angle=30.0, gap=0.1 * w, radius=2.5 * w)),
        ("bpd default", BPDGeometry()),
        ("bpd outer=4 radius", BPDGeometry(r=0.5 * w, outer=4, radius=3.0 * w)),
        ("pd xsplit", SplitGeometry("x")),
    ]


def indicator(geom, wx: float, wy: float, x: np.ndarray, y: np.ndarray) -> list[np.ndarray]:
    """Segment weights (0/1) at the points (x, y), in the order of segment_names."""
    rho = np.hypot(x, y)
    if isinstance(geom, SplitGeometry):
        c = x if geom.axis == "x" else y
        return [c > 0, c < 0]
    if isinstance(geom, QPDGeometry):
        a = math.radians(geom.angle)
        xp = x * math.cos(a) + y * math.sin(a)
        yp = -x * math.sin(a) + y * math.cos(a)
        h = 0.5 * geom.gap
        inside = rho < geom.radius
        return [
            (xp > h) & (yp > h) & inside,
            (xp < -h) & (yp > h) & inside,
            (xp < -h) & (yp < -h) & inside,
            (xp > h) & (yp < -h) & inside,
        ]
    r = geom.center_radius(wx, wy)
    phi = np.degrees(np.arctan2(y, x))
    step = 360.0 / geom.outer
    sector = np.floor(((phi - geom.angle) % 360.0) / step)
    ring = (rho > r) & (rho < geom.radius)
    return [rho < min(r, geom.radius)] + [ring & (sector == k) for k in range(geom.outer)]


def brute_force(geom, modes, grid: int, segments: int | None) -> tuple[np.ndarray, float]:
    """Midpoint-grid beat matrices of the first ``segments`` segments and the time taken."""
    t0 = time.perf_counter()
    arr = np.asarray(modes)
    nmax = int(arr.max())
    lim = tail_cutoff(nmax) / math.sqrt(2)  # in units of w: |x| < lim wx, |y| < lim wy
    s = (np.arange(grid) + 0.5) / grid * 2 * lim - lim
    xs, ys = s * WX, s * WY
    da = (xs[1] - xs[0]) * (ys[1] - ys[0])
    fx = hermite_functions(int(arr[:, 0].max()), math.sqrt(2) * xs / WX)
    fy = hermite_functions(int(arr[:, 1].max()), math.sqrt(2) * ys / WY)
    norm = math.sqrt(2.0 / (WX * WY))
    n_seg = None
    out = None
    chunk = max(1, 40000 // grid)  # rows of the grid per block (keeps F below ~0.3 GB)
    for r0 in range(0, grid, chunk):
        rows = slice(r0, min(grid, r0 + chunk))
        x, y = np.meshgrid(xs, ys[rows], indexing="ij")
        f = (fx[arr[:, 0]][:, :, None] * fy[arr[:, 1]][:, None, rows]).reshape(len(modes), -1)
        f *= norm
        weights = indicator(geom, WX, WY, x.ravel(), y.ravel())
        if n_seg is None:
            n_seg = len(weights) if segments is None else min(segments, len(weights))
            out = np.zeros((n_seg, len(modes), len(modes)))
        for k in range(n_seg):
            out[k] += (f * (weights[k] * da)) @ f.T
    return out, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maxtem", type=int, nargs="+", default=[20, 40])
    ap.add_argument("--grid", type=int, default=400)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--full", action="store_true", help="baseline on every segment")
    args = ap.parse_args()

    print(f"beam wx = {WX} m, wy = {WY} m; baseline grid {args.grid}^2")
    header = f"{'detector':26s} {'maxtem':>6s} {'modesim':>10s} {'baseline':>10s} {'ratio':>7s}"
    print(header + f" {'max |dK|':>9s}")
    for maxtem in args.maxtem:
        modes = modes_of(maxtem)
        beat_matrices(QPDGeometry(angle=45.0), WX, WY, modes)  # warm BLAS and imports
        for label, geom in detectors():
            times = []
            for _ in range(args.repeat):
                segmented._cached.cache_clear()
                t0 = time.perf_counter()
                res = beat_matrices(geom, WX, WY, modes)
                times.append(time.perf_counter() - t0)
            t_ms = min(times)
            n_seg = len(res.segment_names)
            partial = None if (args.full or maxtem <= 20) else 1
            ref, t_bf = brute_force(geom, modes, args.grid, partial)
            if partial is not None:
                t_bf *= n_seg / ref.shape[0]
            dev = np.abs(ref - res.segments[: ref.shape[0]]).max()
            print(
                f"{label:26s} {maxtem:6d} {1e3 * t_ms:8.1f}ms {t_bf:9.2f}s "
                f"{t_bf / t_ms:7.0f} {dev:9.1e}"
            )
        beat_matrices(QPDGeometry(angle=45.0), WX, WY, modes)
        t0 = time.perf_counter()
        for _ in range(100):
            beat_matrices(QPDGeometry(angle=45.0), WX, WY, modes)
        print(f"cached lookup (maxtem {maxtem}): {1e6 * (time.perf_counter() - t0) / 100:.0f} us")


if __name__ == "__main__":
    main()
