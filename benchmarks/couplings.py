"""Benchmark of the coupling matrices: modesim's k_2d against a dense-quadrature baseline.

For maxtem 20, 30, 40 (231, 496, 861 modes) and an astigmatic, mismatched and tilted
interface, times

* ``k_2d`` (Bloch-Messiah reduction + Gauss-Hermite quadrature per plane, then the
  separable 2-D assembly by fancy indexing) and its two 1-D matrices alone (``k_1d x2``);
* the baseline: each 1-D matrix by dense trapezoidal quadrature of hg_1d products on a
  grid that resolves every oscillation (``dense1d``), then the same assembly; ``ratio1d``
  and ``ratio2d`` are baseline time / modesim time for the 1-D kernels and the whole 2-D
  matrix, ``max|diff|`` the largest deviation between the two 2-D matrices;
* ``apply_separable`` (K_2d @ a from Kx, Ky without the N x N matrix) against the dense
  matrix-vector product;
* FINESSE 3's ``make_bayerhelms_matrix`` when finesse is importable (same run).

    python benchmarks/couplings.py [--maxtem 20 30 40] [--repeat 5]

BLAS threads are limited to one (set before numpy is imported): for these sizes threads
only contend.
"""

from __future__ import annotations

import argparse
import math
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from modesim.modal.couplings import apply_separable, k_1d, k_2d
from modesim.modal.modes import all_modes
from modesim.optics.hermite import beam_size, hg_1d

LAMBDA = 1064e-9
QX1, QX2 = complex(0.3, 2.9), complex(-0.2, 2.4)
QY1, QY2 = complex(0.1, 3.2), complex(0.4, 2.8)
GX, GY = 3e-5, -2e-5


def dense_1d(nmax: int, q1: complex, q2: complex, gamma: float) -> np.ndarray:
    """K by the trapezoidal rule on a uniform grid (spectrally accurate, ~1e-12)."""
    k = 2 * math.pi / LAMBDA
    (w1, r1), (w2, r2) = beam_size(q1, LAMBDA), beam_size(q2, LAMBDA)
    half = max(w1, w2) * (math.sqrt(2 * nmax + 1) + 10)
    kmax = 2 * math.sqrt(2 * nmax + 1) / min(w1, w2) + k * half * (abs(r1) + abs(r2))
    kmax += k * abs(gamma)
    x = np.linspace(-half, half, int(2 * half * kmax / 1.2) | 1)
    u2 = hg_1d(nmax, x, q2, LAMBDA)
    u1 = hg_1d(nmax, x, q1, LAMBDA) * np.exp(-1j * k * gamma * x)
    return (u2.conj() * (x[1] - x[0])) @ u1.T


def assemble(modes: np.ndarray, kx: np.ndarray, ky: np.ndarray) -> np.ndarray:
    ns, ms = modes[:, 0], modes[:, 1]
    out = kx[ns][:, ns]
    out *= ky[ms][:, ms]
    return out


def best_of(repeat: int, fn):
    best, value = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = fn()
        best = min(best, time.perf_counter() - t0)
    return best, value


def bench(maxtem: int, repeat: int, make_bayerhelms_matrix) -> str:
    """One table row: times (best of ``repeat``), ratios and deviations at ``maxtem``."""
    modes = all_modes(maxtem)
    t_ours, ours = best_of(repeat, lambda: k_2d(modes, QX1, QX2, QY1, QY2, LAMBDA, 1.0, GX, GY))
    t_1d, (kx, ky) = best_of(
        repeat,
        lambda: (k_1d(maxtem, QX1, QX2, LAMBDA, 1.0, GX), k_1d(maxtem, QY1, QY2, LAMBDA, 1.0, GY)),
    )
    t_dense_1d, (dx, dy) = best_of(
        max(1, repeat // 2),
        lambda: (dense_1d(maxtem, QX1, QX2, GX), dense_1d(maxtem, QY1, QY2, GY)),
    )
    t_asm, dense = best_of(repeat, lambda: assemble(modes, dx, dy))
    t_dense = t_dense_1d + t_asm
    amps = np.ones(len(modes), dtype=complex)
    t_apply, _ = best_of(repeat, lambda: apply_separable(modes, kx, ky, amps))
    t_matvec, _ = best_of(repeat, lambda: ours @ amps)
    line = (
        f"{maxtem:>6} {len(modes):>5} {t_ours * 1e3:>8.2f} {t_1d * 1e3:>8.2f} "
        f"{t_dense_1d * 1e3:>8.2f} {t_dense_1d / t_1d:>7.1f} {t_dense / t_ours:>7.1f} "
        f"{np.abs(ours - dense).max():>9.1e} {t_apply * 1e3:>8.3f} {t_matvec * 1e3:>8.3f}"
    )
    if make_bayerhelms_matrix is not None:
        t_fin, fin = best_of(
            max(1, repeat // 2),
            lambda: make_bayerhelms_matrix(
                QX1, QX2, QY1, QY2, GX, GY, wavelength=LAMBDA, reverse_gouy=True, maxtem=maxtem
            ),
        )
        diff = np.abs(ours - np.asarray(fin.data)).max()
        line += f" {t_fin * 1e3:>10.1f} {t_fin / t_ours:>7.0f} {diff:>9.1e}"
    return line


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maxtem", type=int, nargs="+", default=[20, 30, 40])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    try:
        from finesse.knm.bayerhelms import make_bayerhelms_matrix
    except ImportError:
        make_bayerhelms_matrix = None

    header = (
        f"{'maxtem':>6} {'modes':>5} {'k_2d':>8} {'k_1d x2':>8} {'dense1d':>8} {'ratio1d':>7} "
        f"{'ratio2d':>7} {'max|diff|':>9} {'apply':>8} {'matvec':>8}"
    )
    if make_bayerhelms_matrix is not None:
        header += f" {'FINESSE BH':>10} {'F/k_2d':>7} {'max|diff|':>9}"
    print("times in ms (best of --repeat)")
    print(header)
    for maxtem in args.maxtem:
        print(bench(maxtem, args.repeat, make_bayerhelms_matrix))


if __name__ == "__main__":
    main()
