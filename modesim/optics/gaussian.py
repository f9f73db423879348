"""Gaussian-beam parameter algebra (pure, vectorised numpy functions).

Conventions (docs/conventions.md): the complex beam parameter in a medium of index nr is

    q = z + i zR,        zR = pi w0^2 nr / lambda0,

with z the distance *from* the waist along the direction of travel (z < 0: the waist is
ahead, the beam converges). Equivalently

    1/q = 1/R - i lambda0 / (pi nr w^2).

Every function accepts scalars or numpy arrays (broadcast element-wise) and returns the
same shape. Lengths are in metres, angles in radians. Definitions follow FINESSE 3's
``BeamParam`` so that the trace-only detectors compare one to one (e.g. the divergence is
lambda0 / (pi w0) without the index, as in FINESSE 3).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "beam_size",
    "defocus",
    "divergence",
    "gouy_phase",
    "mismatch",
    "overlap",
    "q_from_w0_z",
    "q_from_w_rc",
    "q_from_zr_z",
    "radius_of_curvature",
    "rayleigh_range",
    "reverse",
    "waist_position",
    "waist_size",
]


def q_from_w0_z(w0: ArrayLike, z: ArrayLike, lambda0: float, nr: float = 1.0) -> np.ndarray:
    """q = z + i pi w0^2 nr / lambda0 from the waist radius w0 (m) and the distance z (m)
    from the waist (z < 0: converging)."""
    w0 = np.asarray(w0, dtype=float)
    return np.asarray(z, dtype=float) + 1j * np.pi * w0 * w0 * nr / lambda0


def q_from_zr_z(zr: ArrayLike, z: ArrayLike) -> np.ndarray:
    """q = z + i zR from the Rayleigh range zR (m) and the distance z (m) from the waist."""
    return np.asarray(z, dtype=float) + 1j * np.asarray(zr, dtype=float)


def q_from_w_rc(w: ArrayLike, rc: ArrayLike, lambda0: float, nr: float = 1.0) -> np.ndarray:
    """q from the beam radius w (m) and wavefront radius of curvature Rc (m, ``inf`` for a
    waist): 1/q = 1/Rc - i lambda0 / (pi nr w^2). Rc > 0: diverging (waist behind)."""
    w = np.asarray(w, dtype=float)
    with np.errstate(divide="ignore"):
        inv_rc = 1.0 / np.asarray(rc, dtype=float)
    return 1.0 / (inv_rc - 1j * lambda0 / (np.pi * nr * w * w))


def rayleigh_range(q: ArrayLike) -> np.ndarray:
    """zR = Im q (m)."""
    return np.imag(q)


def waist_position(q: ArrayLike) -> np.ndarray:
    """z = Re q (m): distance from the waist to this point (FINESSE 3's ``bp ... z``); the
    waist lies a distance -z *ahead* along the direction of travel."""
    return np.real(q)


def beam_size(q: ArrayLike, lambda0: float, nr: float = 1.0) -> np.ndarray:
    """Beam radius w = |q| sqrt(lambda0 / (pi nr zR)) (m, 1/e^2 intensity radius)."""
    q = np.asarray(q, dtype=complex)
    return np.abs(q) * np.sqrt(lambda0 / (nr * np.pi * q.imag))


def waist_size(q: ArrayLike, lambda0: float, nr: float = 1.0) -> np.ndarray:
    """Waist radius w0 = sqrt(lambda0 zR / (pi nr)) (m)."""
    return np.sqrt(lambda0 * np.imag(q) / (np.pi * nr))


def radius_of_curvature(q: ArrayLike) -> np.ndarray:
    """Wavefront radius of curvature R = z (1 + (zR/z)^2) = |q|^2 / z (m); ``inf`` at the
    waist (z = 0). R > 0 for a diverging beam."""
    q = np.asarray(q, dtype=complex)
    z = q.real
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(z == 0.0, np.inf, (z * z + q.imag * q.imag) / np.where(z == 0.0, 1.0, z))
    return r if r.ndim else r[()]


def defocus(q: ArrayLike) -> np.ndarray:
    """Wavefront curvature S = 1/R = z / (z^2 + zR^2) (1/m)."""
    q = np.asarray(q, dtype=complex)
    return q.real / (q.real * q.real + q.imag * q.imag)


def divergence(q: ArrayLike, lambda0: float, nr: float = 1.0) -> np.ndarray:
    """Far-field half-angle divergence lambda0 / (pi w0) (rad), as FINESSE 3 defines it
    (w0 from :func:`waist_size` in the medium; no further division by nr)."""
    return lambda0 / (np.pi * waist_size(q, lambda0, nr))


def gouy_phase(q: ArrayLike) -> np.ndarray:
    """Gouy phase psi = arctan(z / zR) = atan2(Re q, Im q) of the beam at this point (rad),
    relative to the waist. Not an accumulated phase (see modesim.optics.abcd.gouy_shift)."""
    q = np.asarray(q, dtype=complex)
    return np.arctan2(q.real, q.imag)


def reverse(q: ArrayLike) -> np.ndarray:
    """The same beam seen travelling the opposite way: q_rev = -conj(q)."""
    return -np.conj(np.asarray(q, dtype=complex))


def overlap(q1: ArrayLike, q2: ArrayLike) -> np.ndarray:
    """Power overlap of the fundamental modes of two beams at the same plane,

    O = |<u00(q1)|u00(q2)>|^2 = 4 |Im q1 Im q2| / |conj(q1) - q2|^2   (in [0, 1]).
    """
    q1 = np.asarray(q1, dtype=complex)
    q2 = np.asarray(q2, dtype=complex)
    d = np.conj(q1) - q2
    return np.abs(4.0 * q1.imag * q2.imag) / (d.real * d.real + d.imag * d.imag)


def mismatch(q1: ArrayLike, q2: ArrayLike) -> np.ndarray:
    """Power mode mismatch M = 1 - overlap = |q1 - q2|^2 / |q1 - conj(q2)|^2 (in [0, 1]).

    Computed from the right-hand form directly so that a small mismatch keeps its full
    relative precision (1 - O would cancel)."""
    q1 = np.asarray(q1, dtype=complex)
    q2 = np.asarray(q2, dtype=complex)
    a = q1 - q2
    b = q1 - np.conj(q2)
    return (a.real * a.real + a.imag * a.imag) / (b.real * b.real + b.imag * b.imag)
