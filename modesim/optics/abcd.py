"""Ray-transfer (ABCD) matrices of the optical components and the beam-parameter law.

The matrices act on the *reduced* beam parameter q/nr (nr the refractive index of the
medium at each end) and on rays (x, n x'):

    q2/n2 = (A q1/n1 + B) / (C q1/n1 + D).

Sign conventions are those of FINESSE 3 (Siegman, table 15.1), so that traced beam
parameters compare one to one:

* A surface radius of curvature Rc > 0 means the surface looks *concave* to a beam
  arriving on port 1 (side 1) of a mirror or beamsplitter; seen from side 2 it is -Rc.
* Reflection in the x (tangential, in the plane of incidence) plane carries an extra
  overall factor -1: the reflected beam's coordinate system is mirrored (parity), which
  FINESSE 3 keeps in the matrix. It leaves q unchanged (the law above is homogeneous in
  the matrix) but changes the sign of A + D, hence the g-factor and round-trip Gouy
  phase of a cavity with an odd number of x reflections.
* At a beamsplitter with angle of incidence alpha the effective curvatures are
  Rc cos(alpha) (tangential) and Rc / cos(alpha) (sagittal). With the default plane of
  incidence 'xz', x is tangential and y sagittal; 'yz' swaps them.

Every matrix is a float array of shape (2, 2); arguments may be numpy arrays, in which
case the result has shape (..., 2, 2). ``inf`` radii and focal lengths mean flat / no
lens. Lengths in metres, angles of incidence in degrees (as in the layout).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "TotalInternalReflection",
    "beamsplitter_reflection",
    "beamsplitter_transmission",
    "compose",
    "gouy_shift",
    "identity",
    "inverse_propagate_q",
    "lens",
    "mirror_reflection",
    "mirror_transmission",
    "propagate_q",
    "refraction_angle",
    "space",
]


class TotalInternalReflection(ValueError):
    """Snell's law has no real refraction angle (sin alpha2 > 1) at a beamsplitter."""


def _matrix(a: ArrayLike, b: ArrayLike, c: ArrayLike, d: ArrayLike) -> np.ndarray:
    a, b, c, d = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, b, c, d)))
    out = np.empty((*a.shape, 2, 2))
    out[..., 0, 0] = a
    out[..., 0, 1] = b
    out[..., 1, 0] = c
    out[..., 1, 1] = d
    return out


def _inv(x: ArrayLike) -> np.ndarray:
    """1/x with 1/inf = 0 (flat surface, no lens) and no warnings."""
    with np.errstate(divide="ignore"):
        return 1.0 / np.asarray(x, dtype=float)


def identity() -> np.ndarray:
    """The unit matrix: modulators, lasers, ``nothing``, directional beamsplitters."""
    return np.eye(2)


def space(L: ArrayLike, nr: ArrayLike = 1.0) -> np.ndarray:
    """Free propagation over a length L (m) in a medium of index nr: [[1, L/nr], [0, 1]]."""
    return _matrix(1.0, np.asarray(L, dtype=float) / np.asarray(nr, dtype=float), 0.0, 1.0)


def lens(f: ArrayLike) -> np.ndarray:
    """Thin lens of focal length f (m, f > 0 focusing): [[1, 0], [-1/f, 1]]. For an
    ``alens`` use fx for the x plane and fy for the y plane."""
    return _matrix(1.0, 0.0, -_inv(f), 1.0)


def mirror_reflection(Rc: ArrayLike, nr: ArrayLike = 1.0, plane: str = "x") -> np.ndarray:
    """Normal-incidence reflection from a surface of radius Rc (m, > 0 concave to the
    incident beam) in a medium of index nr: s [[1, 0], [-2 nr/Rc, 1]] with s = -1 in the
    x plane (coordinate inversion, FINESSE 3) and +1 in the y plane."""
    m = _matrix(1.0, 0.0, -2.0 * np.asarray(nr, dtype=float) * _inv(Rc), 1.0)
    return -m if plane == "x" else m


def mirror_transmission(Rc: ArrayLike, nr1: ArrayLike = 1.0, nr2: ArrayLike = 1.0) -> np.ndarray:
    """Transmission through a curved interface from index nr1 into nr2:
    [[1, 0], [(nr2 - nr1)/Rc, 1]] (Rc > 0 concave to the incident beam)."""
    dn = np.asarray(nr2, dtype=float) - np.asarray(nr1, dtype=float)
    return _matrix(1.0, 0.0, dn * _inv(Rc), 1.0)


def refraction_angle(alpha_deg: ArrayLike, nr1: ArrayLike, nr2: ArrayLike) -> np.ndarray:
    """Refraction angle (deg) from Snell's law nr1 sin(alpha1) = nr2 sin(alpha2).

    Raises TotalInternalReflection when |sin alpha2| > 1."""
    s = np.asarray(nr1, dtype=float) / np.asarray(nr2, dtype=float) * np.sin(np.radians(alpha_deg))
    if np.any(np.abs(s) > 1.0):
        raise TotalInternalReflection(
            f"total internal reflection: sin(alpha2) = {float(np.max(np.abs(s))):.6g} > 1"
        )
    return np.degrees(np.arcsin(s))


def beamsplitter_reflection(
    Rc: ArrayLike, alpha_deg: ArrayLike, nr: ArrayLike = 1.0, tangential: bool = True
) -> np.ndarray:
    """Reflection from a surface of radius Rc (m) at angle of incidence alpha (deg).

    Effective radius Re = Rc cos(alpha) in the tangential plane (with the FINESSE 3
    coordinate-inversion factor -1) and Re = Rc / cos(alpha) in the sagittal plane:
    s [[1, 0], [-2 nr/Re, 1]]."""
    c = np.cos(np.radians(alpha_deg))
    nr = np.asarray(nr, dtype=float)
    if tangential:
        return -_matrix(1.0, 0.0, -2.0 * nr * _inv(np.asarray(Rc, dtype=float) * c), 1.0)
    return _matrix(1.0, 0.0, -2.0 * nr * c * _inv(Rc), 1.0)


def beamsplitter_transmission(
    Rc: ArrayLike,
    alpha_deg: ArrayLike,
    nr1: ArrayLike = 1.0,
    nr2: ArrayLike = 1.0,
    tangential: bool = True,
) -> np.ndarray:
    """Transmission through a curved interface at angle of incidence alpha1 (deg), from
    index nr1 into nr2, with alpha2 from Snell's law (Siegman table 15.1 f, g):

        tangential: [[cos a2/cos a1, 0], [dn_t/Rc, cos a1/cos a2]],
                    dn_t = (nr2 cos a2 - nr1 cos a1) / (cos a1 cos a2)
        sagittal:   [[1, 0], [(nr2 cos a2 - nr1 cos a1)/Rc, 1]].
    """
    a2 = np.radians(refraction_angle(alpha_deg, nr1, nr2))
    c1 = np.cos(np.radians(alpha_deg))
    c2 = np.cos(a2)
    nr1 = np.asarray(nr1, dtype=float)
    nr2 = np.asarray(nr2, dtype=float)
    dn = nr2 * c2 - nr1 * c1
    if tangential:
        return _matrix(c2 / c1, 0.0, dn / (c1 * c2) * _inv(Rc), c1 / c2)
    return _matrix(1.0, 0.0, dn * _inv(Rc), 1.0)


def compose(*matrices: np.ndarray) -> np.ndarray:
    """The system matrix of elements traversed in the order given: M_n ... M_2 M_1."""
    out = np.eye(2)
    for m in matrices:
        out = np.asarray(m, dtype=float) @ out
    return out


def propagate_q(
    M: ArrayLike, q1: ArrayLike, nr1: ArrayLike = 1.0, nr2: ArrayLike = 1.0
) -> np.ndarray:
    """ABCD law on the reduced parameter: q2 = nr2 (A q1/nr1 + B) / (C q1/nr1 + D).

    ``M`` has shape (..., 2, 2) and broadcasts against ``q1``."""
    M = np.asarray(M, dtype=float)
    qr = np.asarray(q1, dtype=complex) / nr1
    return nr2 * (M[..., 0, 0] * qr + M[..., 0, 1]) / (M[..., 1, 0] * qr + M[..., 1, 1])


def inverse_propagate_q(
    M: ArrayLike, q2: ArrayLike, nr1: ArrayLike = 1.0, nr2: ArrayLike = 1.0
) -> np.ndarray:
    """The q1 that ``M`` maps onto q2 (the inverse ABCD law):
    q1 = nr1 (B - D q2/nr2) / (C q2/nr2 - A)."""
    M = np.asarray(M, dtype=float)
    qr = np.asarray(q2, dtype=complex) / np.asarray(nr2, dtype=float)
    n1 = np.asarray(nr1, dtype=float)
    out: np.ndarray = n1 * (M[..., 0, 1] - M[..., 1, 1] * qr) / (M[..., 1, 0] * qr - M[..., 0, 0])
    return out


def gouy_shift(M: ArrayLike, q1: ArrayLike, nr1: ArrayLike = 1.0) -> np.ndarray:
    """Gouy phase accumulated by the fundamental mode through the system M (rad),
    paper eq. 6:  dpsi = -arg(A + B / (q1/nr1)).

    For free space it is arctan(z2/zR) - arctan(z1/zR); a thin lens adds nothing. (A
    matrix carrying the x-reflection factor -1 gives an extra pi: apply it to spaces or
    to unflipped matrices.)"""
    M = np.asarray(M, dtype=float)
    qr = np.asarray(q1, dtype=complex) / nr1
    return -np.angle(M[..., 0, 0] + M[..., 0, 1] / qr)
