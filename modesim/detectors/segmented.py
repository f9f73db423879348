r"""Segmented photodiodes: which beat matrices a qpd, bpd or split pd produces, and how the
outputs combine them.

A segmented detector is a set of *segments* s with beat matrices K_s (real symmetric,
:mod:`modesim.detectors.segments`) and a set of named *outputs* o, each a fixed linear
combination of segments: K_o = sum_s W[o, s] K_s. The power on output o of the field with
amplitudes a (sqrt(W)) is a^H K_o a; the demodulated signals are built by the solver from
the same quadratic forms between frequency components, a(f2)^H K_o a(f1)
(:func:`segment_beats` evaluates them for stacks of amplitude vectors).

Coordinates: x, y are the axes of the local HG basis at the detector node (beam axis at
the origin). Detector-frame coordinates x' = x cos(angle) + y sin(angle),
y' = -x sin(angle) + y cos(angle): the pattern is the un-rotated one turned
counter-clockwise by ``angle`` (degrees) about the beam axis.

``qpd`` (angle, gap, radius)::

                  y'
             seg2 | seg1         seg1: x' > gap/2,  y' > gap/2
          --------+-------- x'   seg2: x' < -gap/2, y' > gap/2
             seg3 | seg4         seg3: x' < -gap/2, y' < -gap/2
                                 seg4: x' > gap/2,  y' < -gap/2
  and x^2 + y^2 < radius^2 on every segment (gap: full width of the dead cross, m).

  Outputs (weight as a function of the point, outside the dead cross and radius):
    seg1..seg4  1 on the segment
    sum         seg1 + seg2 + seg3 + seg4                  1
    pitch       seg1 + seg2 - seg3 - seg4  (upper - lower)  sign(y')
    yaw         seg1 + seg4 - seg2 - seg3  (right - left)   sign(x')
    pringle     seg2 + seg4 - seg1 - seg3                  -sign(x' y')
  For angle = 45, -sign(x' y') = sign(x^2 - y^2): the pringle output is the paper's QPD
  behind a mode converter whose cylindrical-lens axes are x and y (+1 on the x-axis
  lobes, -1 on the y-axis lobes).

``bpd`` (r, rw, outer, angle, radius)::

  seg0 = centre disc rho < r, with r given in m or, when r is None, r = rw * w with
  w = sqrt(wx wy) (the beam radius for a round beam, the geometric mean for an
  astigmatic one; recomputed whenever the beam at the detector changes).
  seg1..segK (K = outer): the ring r < rho < radius split into K equal sectors, segment k
  spanning the polar angles [angle + (k-1) 360/K, angle + k 360/K) (counter-clockwise from
  +x, degrees).

  Outputs:
    seg0..segK  1 on the segment
    center      seg0
    outer       seg1 + ... + segK
    mm          center - outer   (the paper's BPD: +1 inside r, -1 on the ring)
    sum         center + outer
    pitch       sum_k sin(phi_k) seg_k   phi_k = angle + (k - 1/2) 360/K, the centre angle
    yaw         sum_k cos(phi_k) seg_k   of ring segment k (so pitch ~ y, yaw ~ x)
  If radius <= r the ring is empty (its matrices are zero).

``pd``/``pd1``/``pd2`` with ``pdtype=xsplit`` (``ysplit``): segments ``pos`` (x > 0; y > 0)
and ``neg`` (x < 0; y < 0); outputs pos, neg, sum and ``split`` = pos - neg, weight sign(x)
(sign(y)): the value FINESSE 3 reports for these pdtypes (its XSPLIT table has
<00|M|10> = +sqrt(2/pi), i.e. x > 0 counts positive; checked in
tests/detectors/test_matrix_elements.py). ``primary`` names that output.

Cache: :func:`beat_matrices` is a pure function of (geometry, wx, wy, mode list) behind an
``functools.lru_cache``; a sweep that does not change the beam at the detector gets the same
(read-only) arrays back without recomputation.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from numbers import Real

import numpy as np

from modesim.detectors.segments import (
    annular_sector_matrix,
    disc_matrix,
    quadrant_matrix,
    rectangle_matrix,
)
from modesim.errors import ModesimError, SourcePos, did_you_mean
from modesim.model.core import Detector

#: Default centre radius of a bpd in units of the beam radius: w/sqrt2, the radius at which
#: LG01 has its node (maximum mode-mismatch gain, paper appendix).
BPD_DEFAULT_RW = 0.70710678
#: The pdtype names understood on pd/pd1/pd2 (besides None = single element).
PDTYPES = ("xsplit", "ysplit")


# ----------------------------------------------------------------------------- geometries
@dataclass(frozen=True)
class QPDGeometry:
    """Quadrant photodiode: rotation ``angle`` (deg), dead-cross full width ``gap`` (m),
    active radius ``radius`` (m, inf = unlimited)."""

    angle: float = 0.0
    gap: float = 0.0
    radius: float = math.inf


@dataclass(frozen=True)
class BPDGeometry:
    """Bullseye photodiode: centre radius ``r`` (m) or ``rw`` times sqrt(wx wy) when r is
    None; ``outer`` ring segments starting at ``angle`` (deg); active radius ``radius`` (m)."""

    r: float | None = None
    rw: float = BPD_DEFAULT_RW
    outer: int = 3
    angle: float = 0.0
    radius: float = math.inf

    def center_radius(self, wx: float, wy: float) -> float:
        """Centre-disc radius (m): r, or rw sqrt(wx wy) for the beam radii wx, wy (m)."""
        return float(self.r) if self.r is not None else self.rw * math.sqrt(wx * wy)


@dataclass(frozen=True)
class SplitGeometry:
    """Split photodiode of FINESSE's pdtype: ``axis`` 'x' (xsplit, weight sign(x)) or 'y'."""

    axis: str = "x"


Geometry = QPDGeometry | BPDGeometry | SplitGeometry


# ----------------------------------------------------------------------------- outputs
@dataclass(frozen=True, eq=False)
class SegmentedBeatMatrices:
    """Beat matrices of one detector for one beam (wx, wy) and mode list.

    ``segments[s]`` is K_s (shape (S, N, N), real symmetric, read-only) for the segment named
    ``segment_names[s]``; output ``output_names[o]`` is sum_s ``weights[o, s]`` K_s (the
    names and weights are those of :func:`detector_layout`). ``primary`` is the output
    reported under the detector's own name (split pds), else None.
    """

    geometry: Geometry
    wx: float
    wy: float
    modes: tuple[tuple[int, int], ...]
    segment_names: tuple[str, ...]
    segments: np.ndarray
    output_names: tuple[str, ...]
    weights: np.ndarray
    primary: str | None = None

    def output_index(self, name: str) -> int:
        """Row of ``weights`` for the output ``name`` (KeyError if unknown)."""
        try:
            return self.output_names.index(name)
        except ValueError:
            raise KeyError(f"no output {name!r}; outputs are {self.output_names}") from None

    def matrix(self, name: str) -> np.ndarray:
        """K_o = sum_s W[o, s] K_s for the output ``name``, shape (N, N)."""
        return np.tensordot(self.weights[self.output_index(name)], self.segments, axes=1)

    def output_matrices(self) -> np.ndarray:
        """Every output matrix, shape (len(output_names), N, N)."""
        return np.tensordot(self.weights, self.segments, axes=1)


def _cos_sin_deg(a: float) -> tuple[float, float]:
    """cos, sin of ``a`` degrees, exact at multiples of 90 (so e.g. yaw has no 6e-17 terms)."""
    turns = a / 90.0
    if turns == round(turns):
        return {0: (1.0, 0.0), 1: (0.0, 1.0), 2: (-1.0, 0.0), 3: (0.0, -1.0)}[round(turns) % 4]
    r = math.radians(a)
    return math.cos(r), math.sin(r)


@dataclass(frozen=True, eq=False)
class DetectorLayout:
    """Names and output weights of a detector geometry (independent of the beam).

    Output ``output_names[o]`` is sum_s ``weights[o, s]`` segment ``segment_names[s]``;
    ``primary`` is the output reported under the detector's own name (split pds), else None.
    """

    segment_names: tuple[str, ...]
    output_names: tuple[str, ...]
    weights: np.ndarray
    primary: str | None = None


@functools.lru_cache(maxsize=64)
def detector_layout(geometry: Geometry) -> DetectorLayout:
    """Segment names, output names and weights of ``geometry`` (module docstring), e.g. for
    allocating result columns ``NAME.<output>`` before anything is computed."""
    if isinstance(geometry, QPDGeometry):
        segs = ("seg1", "seg2", "seg3", "seg4")
        names = (*segs, "sum", "pitch", "yaw", "pringle")
        rows = [
            [1, 0, 0, 0],
            [0, 1, 0, 0],
            [0, 0, 1, 0],
            [0, 0, 0, 1],
            [1, 1, 1, 1],
            [1, 1, -1, -1],
            [1, -1, -1, 1],
            [-1, 1, -1, 1],
        ]
        primary = None
    elif isinstance(geometry, BPDGeometry):
        k_out = geometry.outer
        step = 360.0 / k_out
        segs = tuple(f"seg{k}" for k in range(k_out + 1))
        eye = np.eye(k_out + 1)
        center, outer = eye[0], np.r_[0.0, np.ones(k_out)]
        cs = np.array([_cos_sin_deg(geometry.angle + (k + 0.5) * step) for k in range(k_out)])
        rows = [
            *eye,
            center,
            outer,
            center - outer,
            center + outer,
            np.r_[0.0, cs[:, 1]],
            np.r_[0.0, cs[:, 0]],
        ]
        names = (*segs, "center", "outer", "mm", "sum", "pitch", "yaw")
        primary = None
    elif isinstance(geometry, SplitGeometry):
        segs = ("pos", "neg")
        names = ("pos", "neg", "sum", "split")
        rows = [[1, 0], [0, 1], [1, 1], [1, -1]]
        primary = "split"
    else:
        raise TypeError(f"not a detector geometry: {geometry!r}")
    weights = np.array(rows, dtype=np.float64)
    weights.flags.writeable = False
    return DetectorLayout(segs, names, weights, primary)


def _segment_matrices(geometry: Geometry, wx: float, wy: float, modes) -> list[np.ndarray]:
    """K_s for every segment of ``geometry``, in the order of its layout's segment_names."""
    g = geometry
    if isinstance(g, QPDGeometry):
        return [quadrant_matrix(modes, wx, wy, q, g.angle, g.gap, g.radius) for q in (1, 2, 3, 4)]
    if isinstance(g, BPDGeometry):
        r = g.center_radius(wx, wy)
        step = 360.0 / g.outer
        ring = [
            annular_sector_matrix(
                modes, wx, wy, g.angle + k * step, g.angle + (k + 1) * step, r, g.radius
            )
            for k in range(g.outer)
        ]
        return [disc_matrix(modes, wx, wy, min(r, g.radius)), *ring]
    full = (-math.inf, math.inf)
    pos, neg = (0.0, math.inf), (-math.inf, 0.0)
    if g.axis == "x":
        return [
            rectangle_matrix(modes, wx, wy, pos, full),
            rectangle_matrix(modes, wx, wy, neg, full),
        ]
    return [rectangle_matrix(modes, wx, wy, full, pos), rectangle_matrix(modes, wx, wy, full, neg)]


@functools.lru_cache(maxsize=128)
def _cached(
    geometry: Geometry, wx: float, wy: float, modes: tuple[tuple[int, int], ...]
) -> SegmentedBeatMatrices:
    layout = detector_layout(geometry)
    segments = np.stack(_segment_matrices(geometry, wx, wy, modes))
    segments.flags.writeable = False
    return SegmentedBeatMatrices(
        geometry,
        wx,
        wy,
        modes,
        layout.segment_names,
        segments,
        layout.output_names,
        layout.weights,
        layout.primary,
    )


def beat_matrices(
    geometry: Geometry, wx: float, wy: float, modes: Sequence[tuple[int, int]] | np.ndarray
) -> SegmentedBeatMatrices:
    """All segment beat matrices of a detector for the beam radii wx, wy (m) at its node and
    the HG mode list ``modes`` ((n, m) pairs, in the order of the amplitude vectors).

    Cached on (geometry, wx, wy, modes) exactly (floats compared as given): repeated calls
    with an unchanged beam return the same read-only arrays.
    """
    wx, wy = float(wx), float(wy)
    if not (math.isfinite(wx) and math.isfinite(wy) and wx > 0.0 and wy > 0.0):
        raise ValueError(f"beam radii must be finite and > 0, got wx={wx}, wy={wy}")
    if isinstance(modes, np.ndarray):
        key = tuple(map(tuple, modes.astype(np.int64).reshape(-1, 2).tolist()))
    else:
        key = tuple((int(n), int(m)) for n, m in modes)
    return _cached(geometry, wx, wy, key)


def beat_matrices_for_beam(
    geometry: Geometry,
    qx: complex,
    qy: complex,
    wavelength: float,
    modes: Sequence[tuple[int, int]],
    nr: float = 1.0,
) -> SegmentedBeatMatrices:
    """:func:`beat_matrices` for the beam parameters qx, qy (m, in the medium of index nr).

    Only the beam radii matter: the wavefront curvature cancels in conj(u_i) u_j.
    """
    from modesim.optics.hermite import beam_size

    wx = beam_size(qx, wavelength, nr)[0]
    wy = beam_size(qy, wavelength, nr)[0]
    return beat_matrices(geometry, wx, wy, modes)


def beat_cache_info():
    """Statistics of the beat-matrix cache (functools.lru_cache ``CacheInfo``)."""
    return _cached.cache_info()


def segment_beats(
    matrices: np.ndarray, a_left: np.ndarray, a_right: np.ndarray | None = None
) -> np.ndarray:
    """Quadratic forms S[..., s] = a_left[...]^H K_s a_right[...] for a stack of matrices.

    ``matrices`` has shape (S, N, N) (segments or outputs); ``a_left``, ``a_right`` are
    amplitude vectors (sqrt(W)) of shape (..., N) that broadcast (sweep points,
    frequencies, ...); a_right defaults to a_left (DC power, W). Returns shape (..., S).
    """
    a_left = np.asarray(a_left)
    a_right = a_left if a_right is None else np.asarray(a_right)
    ka = np.einsum("sij,...j->...si", matrices, a_right)
    return np.einsum("...i,...si->...s", a_left.conj(), ka)


# ----------------------------------------------------------------------------- user input
def _number(
    params: Mapping, name: str, default, pos: SourcePos | None, kind: str, allow_none=False
):
    v = params.get(name, default)
    if v is None:
        if allow_none:
            return None
        v = default
    if isinstance(v, bool) or not isinstance(v, Real):
        raise ModesimError.at(
            f"{kind} parameter '{name}' must be a number, got {v!r}",
            pos,
            f"write e.g. {name}={default if default is not None else 1e-3}",
        )
    v = float(v)
    if math.isnan(v):
        raise ModesimError.at(f"{kind} parameter '{name}' is NaN", pos, f"give {name} a value")
    return v


def geometry_from_params(
    kind: str, params: Mapping, pos: SourcePos | None = None
) -> Geometry | None:
    """Validated geometry of a detector declaration, or None for an unsegmented pd.

    ``kind`` is the canonical detector kind ('qpd', 'bpd', 'pd', 'pd1', 'pd2'); ``params``
    its evaluated parameters (missing or None entries take the defaults of the issue:
    qpd angle=0 gap=0 radius=inf; bpd r=None rw=0.70710678 outer=3 angle=0 radius=inf;
    pd pdtype=None). Raises ModesimError (at ``pos``) for invalid values.
    """
    if kind == "qpd":
        angle = _number(params, "angle", 0.0, pos, kind)
        gap = _number(params, "gap", 0.0, pos, kind)
        radius = _number(params, "radius", math.inf, pos, kind)
        if not math.isfinite(angle):
            raise ModesimError.at("qpd angle must be finite (degrees)", pos, "e.g. angle=45")
        if not (math.isfinite(gap) and gap >= 0.0):
            raise ModesimError.at(
                f"qpd gap must be a finite width >= 0 (m), got {gap}", pos, "e.g. gap=50u"
            )
        if not radius > 0.0:
            raise ModesimError.at(
                f"qpd radius must be > 0 (m), got {radius}", pos, "omit radius for no limit"
            )
        if gap >= math.sqrt(2.0) * radius:
            raise ModesimError.at(
                f"qpd gap={gap} leaves no active area inside radius={radius} "
                "(needs gap < sqrt(2) radius)",
                pos,
                "reduce gap or increase radius",
            )
        return QPDGeometry(angle=angle, gap=gap, radius=radius)
    if kind == "bpd":
        r = _number(params, "r", None, pos, kind, allow_none=True)
        rw = _number(params, "rw", BPD_DEFAULT_RW, pos, kind)
        outer = params.get("outer", 3)
        outer = 3 if outer is None else outer
        angle = _number(params, "angle", 0.0, pos, kind)
        radius = _number(params, "radius", math.inf, pos, kind)
        if r is not None and not (math.isfinite(r) and r > 0.0):
            raise ModesimError.at(
                f"bpd centre radius r must be finite and > 0 (m), got {r}",
                pos,
                "omit r to use rw times the beam radius",
            )
        if r is None and not (math.isfinite(rw) and rw > 0.0):
            raise ModesimError.at(
                f"bpd rw must be finite and > 0, got {rw}", pos, "e.g. rw=0.70710678"
            )
        if (
            isinstance(outer, bool)
            or not isinstance(outer, Real)
            or outer != int(outer)
            or outer < 1
        ):
            raise ModesimError.at(
                f"bpd outer must be a whole number of ring segments >= 1, got {outer!r}",
                pos,
                "e.g. outer=3",
            )
        if not math.isfinite(angle):
            raise ModesimError.at("bpd angle must be finite (degrees)", pos, "e.g. angle=0")
        if not radius > 0.0:
            raise ModesimError.at(
                f"bpd radius must be > 0 (m), got {radius}", pos, "omit radius for no limit"
            )
        return BPDGeometry(r=r, rw=rw, outer=int(outer), angle=angle, radius=radius)
    if kind in ("pd", "pd1", "pd2"):
        pdtype = params.get("pdtype")
        if pdtype is None:
            return None
        if not isinstance(pdtype, str):
            raise ModesimError.at(
                f"pdtype must be a name, got {pdtype!r}", pos, "pdtype=xsplit or pdtype=ysplit"
            )
        name = pdtype.lower()
        if name in ("single", "none"):
            return None
        if name not in PDTYPES:
            hint = did_you_mean(name, PDTYPES) or "pdtype is xsplit or ysplit"
            raise ModesimError.at(f"unknown pdtype '{pdtype}'", pos, hint)
        return SplitGeometry(axis=name[0])
    raise ValueError(f"detector kind {kind!r} has no segment geometry")


def geometry_for(detector: Detector) -> Geometry | None:
    """:func:`geometry_from_params` for a model :class:`~modesim.model.core.Detector`."""
    return geometry_from_params(detector.kind, detector.params, detector.pos)
