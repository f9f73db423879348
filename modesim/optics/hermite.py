"""Hermite-Gauss mode functions (Gouy-phase-free convention of docs/conventions.md).

Per plane, the mode of order n for the beam parameter q (in the medium, index nr) is

    u_n(x; q) = sqrt(sqrt2 / w) phi_n(sqrt2 x / w) exp(-i k x^2 / (2 R)),   k = 2 pi nr / lambda0,

with w and R from 1/q = 1/R - i lambda0 / (pi nr w^2), and phi_n the orthonormal Hermite
functions

    phi_n(xi) = (2^n n! sqrt(pi))^(-1/2) H_n(xi) exp(-xi^2 / 2),   int phi_n phi_m dxi = delta_nm.

So int |u_n|^2 dx = 1 (x in m, u_n in m^-1/2), and u_nm(x, y) = u_n(x; qx) u_m(y; qy) is
normalised in the plane (m^-1). No Gouy-phase factor appears: modesim (like FINESSE 3)
carries the Gouy phase in the propagation through spaces.

The Hermite functions come from the normalised three-term recurrence

    phi_0 = pi^(-1/4) exp(-xi^2/2),   phi_1 = sqrt2 xi phi_0,
    phi_{n+1} = sqrt(2/(n+1)) xi phi_n - sqrt(n/(n+1)) phi_{n-1},

which involves no factorials. The Gaussian factor is kept as a separate power of two
(mantissa/exponent pair, recombined with ``np.ldexp``) so that nothing underflows before
the polynomial growth has been applied: phi_n is accurate wherever it is representable,
e.g. phi_100(40) ~ 1e-251 although exp(-800) itself is not a double.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

#: ln 2, used to split exp(-xi^2/2) into a mantissa and a power of two.
_LN2 = float(np.log(2.0))
#: Rescale the recurrence mantissas when they exceed 2^_RESCALE_BITS (keeps far from overflow).
_RESCALE_BITS = 400


def beam_size(q: complex, wavelength: float, nr: float = 1.0) -> tuple[float, float]:
    """Beam radius w (m) and inverse wavefront curvature 1/R (1/m) of the beam parameter q.

    From 1/q = 1/R - i lambda0 / (pi nr w^2), with q in the medium of index nr.
    Raises ValueError if Im q <= 0 (not a confined Gaussian beam).
    """
    q = complex(q)
    if not q.imag > 0.0:
        raise ValueError(f"beam parameter q = {q} must have Im(q) > 0 (Rayleigh range)")
    inv_q = 1.0 / q
    w = math.sqrt(-wavelength / (math.pi * nr * inv_q.imag))
    return w, inv_q.real


def hermite_functions(nmax: int, xi: np.ndarray) -> np.ndarray:
    """Orthonormal Hermite functions phi_0 .. phi_nmax at the points ``xi``.

    phi_n(xi) = (2^n n! sqrt(pi))^(-1/2) H_n(xi) exp(-xi^2/2)  (dimensionless),
    computed by the normalised three-term recurrence (module docstring) with the Gaussian
    factor held as a separate power of two, so there is neither overflow nor premature
    underflow for large n and |xi|.

    Returns a float64 array of shape (nmax + 1, *xi.shape).
    """
    if nmax < 0:
        raise ValueError(f"nmax must be >= 0, got {nmax}")
    xi = np.asarray(xi, dtype=np.float64)
    out = np.empty((nmax + 1, *xi.shape), dtype=np.float64)

    # exp(-xi^2/2) = 2^e * mantissa with t = xi^2 / (2 ln2), e = -ceil(t): the integer
    # exponent e carries the underflow.
    t = 0.5 * xi * xi / _LN2
    e = -np.ceil(t)
    # The mantissa exp(-xi^2/2 - e ln2) = exp((ceil(t) - t) ln2) lies in [1, 2); evaluating it
    # with exp keeps the relative accuracy of exp(-xi^2/2) (error ~ eps xi^2, as inherent).
    mant = np.pi**-0.25 * np.exp(-0.5 * xi * xi - e * _LN2)
    expo = e.astype(np.int64)

    # Mantissa recurrence. Per step max(|p_n|, |p_n-1|) grows at most by g = sqrt2 max|xi| + 1,
    # so chunks of L = 400 / log2(g) steps cannot overflow; after each chunk its rows get
    # their power of two (one ldexp) and the two working rows are renormalised per point.
    g = np.sqrt(2.0) * float(np.max(np.abs(xi), initial=0.0)) + 1.0
    chunk = nmax if g <= 1.0 else max(1, int(_RESCALE_BITS // np.log2(g)))
    coef_a = np.sqrt(2.0 / np.arange(1, nmax + 1))
    coef_b = np.sqrt(np.arange(nmax) / np.arange(1, nmax + 1))
    p_prev = np.zeros_like(xi)
    p_cur = mant
    out[0] = mant
    start = 0
    while start < nmax:
        stop = min(nmax, start + chunk)
        for n in range(start, stop):
            # phi_{n+1} = sqrt(2/(n+1)) xi phi_n - sqrt(n/(n+1)) phi_{n-1}
            p_next = out[n + 1]
            np.multiply(xi, p_cur, out=p_next)
            p_next *= coef_a[n]
            p_next -= coef_b[n] * p_prev
            p_prev, p_cur = p_cur, p_next
        rows = out[start + 1 : stop + 1]
        if stop < nmax:
            # Renormalise the working pair by the same power of two (exact), per point.
            _, shift = np.frexp(np.maximum(np.abs(p_prev), np.abs(p_cur)))
            p_prev = np.ldexp(p_prev, -shift)
            p_cur = np.ldexp(p_cur, -shift)
        else:
            shift = 0
        if np.any(expo):
            rows[...] = np.ldexp(rows, expo)
        expo = expo + shift
        start = stop
    if np.any(e):
        out[0] = np.ldexp(out[0], e.astype(np.int64))
    return out


def hg_1d(nmax: int, x: np.ndarray, q: complex, wavelength: float, nr: float = 1.0) -> np.ndarray:
    """One-plane HG mode functions u_0 .. u_nmax (m^-1/2) at positions ``x`` (m).

    u_n(x; q) = sqrt(sqrt2 / w) phi_n(sqrt2 x / w) exp(-i k x^2 / (2 R)),
    k = 2 pi nr / wavelength, with w, 1/R from 1/q = 1/R - i wavelength / (pi nr w^2)
    (q in the medium). Gouy-phase-free: u_n(0; q) is real for even n.

    Returns a complex128 array of shape (nmax + 1, *x.shape).
    """
    x = np.asarray(x, dtype=np.float64)
    w, inv_r = beam_size(q, wavelength, nr)
    k = 2.0 * np.pi * nr / wavelength
    phi = hermite_functions(nmax, np.sqrt(2.0) * x / w)
    curvature = np.exp(-0.5j * k * inv_r * x * x)
    return (np.sqrt(np.sqrt(2.0) / w) * phi) * curvature


def hg_2d(
    modes: np.ndarray | Sequence[Sequence[int]],
    x: np.ndarray,
    y: np.ndarray,
    qx: complex,
    qy: complex,
    wavelength: float,
    nr: float = 1.0,
) -> np.ndarray:
    """HG modes u_nm(x, y) = u_n(x; qx) u_m(y; qy) (m^-1) for each (n, m) row of ``modes``.

    ``x`` and ``y`` (m) broadcast against each other (e.g. ``x[None, :]`` and ``y[:, None]``
    for a grid). Each 1-D family is computed once up to the largest order needed and the
    products are formed by fancy indexing.

    Returns a complex128 array of shape (len(modes), *broadcast(x, y).shape).
    """
    modes = np.asarray(modes, dtype=np.int64).reshape(-1, 2)
    if modes.size and modes.min() < 0:
        raise ValueError("mode indices must be >= 0")
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    shape = np.broadcast_shapes(x.shape, y.shape)
    if modes.shape[0] == 0:
        return np.empty((0, *shape), dtype=np.complex128)
    ux = hg_1d(int(modes[:, 0].max()), x, qx, wavelength, nr)
    uy = hg_1d(int(modes[:, 1].max()), y, qy, wavelength, nr)
    return ux[modes[:, 0]] * uy[modes[:, 1]]
