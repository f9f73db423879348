"""Closed forms the paper tests compare modesim with (independent of modesim's solver).

HG00 of one beam in the HG basis of another (1-D, Gouy-phase-free modes of
docs/conventions.md, both evaluated on the same plane). With beta = i k w^2 (1/q' - 1/q)/4
(w the radius of the basis beam q at that plane),

    <u_n(q)|u_0(q')> = 0 for odd n,
    <u_2k(q)|u_0(q')> = sqrt(w/w') (1 + beta)^(-1/2) sqrt((2k)!)/(2^k k!) (-beta/(1 + beta))^k,

from int H_2k(x) exp(-a x^2) dx = sqrt(pi/a) (2k)!/k! (1/a - 1)^k with a = 1 + beta
(Re a > 0 always: the principal root is the right one).

Cavity reflection of a two-mirror cavity (FINESSE 3 sign conventions, docs/conventions.md:
reflections r, transmissions i t, the tuning phase omitted) for a mode whose round trip
phase is theta (RF delay and Gouy phase):

    rho(theta) = r1 - t1^2 r2 e^{i theta} / (1 - r1 r2 e^{i theta}).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import gammaln

LAMBDA0 = 1064e-9
C0 = 299792458.0


def beam_radius(q: complex, wavelength: float = LAMBDA0) -> float:
    """w (m) of the beam parameter q (m): 1/q = 1/R - i lambda/(pi w^2)."""
    return math.sqrt(wavelength / (math.pi * (-1.0 / q).imag))


def hg00_overlaps(q_beam: complex, q_basis: complex, nmax: int) -> np.ndarray:
    """c_n = <u_n(q_basis)|u_0(q_beam)>, n = 0..nmax (1-D, same plane), closed form."""
    w = beam_radius(q_basis)
    wp = beam_radius(q_beam)
    k = 2 * math.pi / LAMBDA0
    beta = 1j * k * w**2 * (1 / q_beam - 1 / q_basis) / 4
    c = np.zeros(nmax + 1, dtype=complex)
    kk = np.arange(nmax // 2 + 1)
    log_coef = 0.5 * gammaln(2 * kk + 1) - kk * math.log(2.0) - gammaln(kk + 1)
    c[0::2] = math.sqrt(w / wp) / np.sqrt(1 + beta) * np.exp(log_coef) * (-beta / (1 + beta)) ** kk
    return c


def hg_modes(maxtem: int) -> list[tuple[int, int]]:
    """modesim's mode order: by n + m, then n descending."""
    return [(n, order - n) for order in range(maxtem + 1) for n in range(order, -1, -1)]


def round_overlaps(q_beam: complex, q_basis: complex, maxtem: int) -> np.ndarray:
    """c_nm = c_n c_m over :func:`hg_modes` (a round beam in a round basis)."""
    c = hg00_overlaps(q_beam, q_basis, maxtem)
    return np.array([c[n] * c[m] for n, m in hg_modes(maxtem)])


def overlap_tail(q_beam: complex, q_basis: complex, order: int, far: int = 400) -> float:
    """sum over n + m > order of |c_n c_m| (to n + m <= far): a bound on what a diode
    (|weight| <= 1) can read from the modes beyond ``order``."""
    c = np.abs(hg00_overlaps(q_beam, q_basis, far))
    n = np.arange(far + 1)
    keep = (n[:, None] + n[None, :] > order) & (n[:, None] + n[None, :] <= far)
    return float(np.sum(np.outer(c, c)[keep]))


def cavity_reflectivity(theta: np.ndarray | float, r1: float, t1: float, r2: float) -> np.ndarray:
    """rho(theta) = r1 - t1^2 r2 e^{i theta} / (1 - r1 r2 e^{i theta}) (see module doc)."""
    e = np.exp(1j * np.asarray(theta))
    return r1 - t1**2 * r2 * e / (1 - r1 * r2 * e)
