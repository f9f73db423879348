"""Photodiode outputs: DC power and demodulated beat signals, with an optional
segment weight.

At a node the field of frequency offset f_k is sum_i a_i(f_k) u_i (sqrt(W)). For a
detector weight w(x, y) with beat matrix K[i, j] = int w conj(u_i) u_j (identity for a
plain photodiode) the Gram matrix of the frequencies is

    G[k, l] = a(f_k)^H K a(f_l)                                            (W)

and (docs/conventions.md section 6, verified against FINESSE 3.0.2):

- DC:            P = sum_k G[k, k]
- one demodulation at f:  C(f) = sum over pairs with f_l - f_k = +f of G[k, l];
  output Re(C e^{-i phase}) (phase in degrees), or the complex C when phase is None.
  C is the time average of P(t) cos(2 pi f t + phase) written as a phasor (no factor 2).
- two demodulations:  Z = (C(f1 + f2) e^{-i p1} + C(f2 - f1) e^{+i p1}) / 2, output
  Re(Z e^{-i p2}), or complex Z when p2 is None.
"""

from __future__ import annotations

import numpy as np

from modesim.modal.frequencies import FREQ_TOL


def gram(amplitudes: np.ndarray, beat: np.ndarray | None = None) -> np.ndarray:
    """G[k, l] = a_k^H K a_l for amplitudes (F, N) and beat matrix K (N, N) or None (= I)."""
    a = np.asarray(amplitudes)
    ka = a if beat is None else a @ np.asarray(beat).T
    return a.conj() @ ka.T


def dc_power(g: np.ndarray) -> float:
    """Sum of the diagonal of the Gram matrix (W); real for a Hermitian K."""
    return float(np.real(np.trace(g)))


def demodulate(g: np.ndarray, offsets: np.ndarray, f: float) -> complex:
    """C(f) = sum over (k, l) with f_l - f_k = f of G[k, l] (W)."""
    diff = offsets[None, :] - offsets[:, None]
    mask = np.abs(diff - f) <= FREQ_TOL
    return complex(np.sum(g[mask]))


def with_phase(c: complex, phase_deg: float | None) -> complex | float:
    """Re(c e^{-i phase}) for a given phase (deg), else c itself."""
    if phase_deg is None:
        return c
    return float(np.real(c * np.exp(-1j * np.deg2rad(phase_deg))))


def demodulate_twice(
    g: np.ndarray,
    offsets: np.ndarray,
    f1: float,
    phase1: float,
    f2: float,
    phase2: float | None,
) -> complex | float:
    """Z = (C(f1 + f2) e^{-i p1} + C(f2 - f1) e^{+i p1}) / 2, then :func:`with_phase`."""
    p1 = np.deg2rad(phase1)
    z = 0.5 * (
        demodulate(g, offsets, f1 + f2) * np.exp(-1j * p1)
        + demodulate(g, offsets, f2 - f1) * np.exp(1j * p1)
    )
    return with_phase(complex(z), phase2)


def output_from_gram(
    g: np.ndarray,
    offsets: np.ndarray,
    demod: tuple[tuple[float, float | None], ...],
) -> complex | float:
    """A photodiode's output from its Gram matrix ``g`` (see module docstring).

    ``demod`` is () for DC, ((f, phase),) for one demodulation, ((f1, p1), (f2, p2)) for
    two (phases in degrees, the last may be None for a complex output).
    """
    if not demod:
        return dc_power(g)
    if len(demod) == 1:
        (f, phase) = demod[0]
        return with_phase(demodulate(g, offsets, f), phase)
    (f1, p1), (f2, p2) = demod
    return demodulate_twice(g, offsets, f1, 0.0 if p1 is None else p1, f2, p2)


def photodiode_output(
    amplitudes: np.ndarray,
    offsets: np.ndarray,
    beat: np.ndarray | None,
    demod: tuple[tuple[float, float | None], ...],
) -> complex | float:
    """The output of a photodiode with beat matrix ``beat`` (None: a plain diode) for the
    amplitudes (F, N) at offsets (F,); ``demod`` as in :func:`output_from_gram`."""
    return output_from_gram(gram(amplitudes, beat), offsets, demod)
