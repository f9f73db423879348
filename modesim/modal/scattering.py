"""Modal scattering operators of every optical edge, for one parameter point.

An edge (source node -> target node, through a component or along a space) maps the
amplitude vector a (sqrt(W), one entry per HG mode, at frequency offset f) to

    a_target = s(f) * D @ (d * a_source)        (D dense, d diagonal; either may be absent)

where s(f) is the component's scalar amplitude (reflectivity, transmission, propagation
phase), d a per-mode phase (Gouy phase along a space) and D a dense coupling matrix:
the change of HG basis from the ABCD-propagated beam to the target node's traced beam
(mode mismatch) and/or a tilt, followed on reflections by FINESSE 3's x-parity flip.
Conventions (docs/conventions.md, all verified against FINESSE 3.0.2):

- mirror, p1->p1: r exp(+2i phi_f); p2->p2: r exp(-2i phi_f); transmission i t;
  phi_f = radians(phi) (f0 + f)/f0.
- beamsplitter: p1<->p2 r exp(+2i phi_f cos alpha), p3<->p4 r exp(-2i phi_f cos alpha),
  transmissions i t.
- every reflection multiplies output mode (n, m) by (-1)^n.
- space: exp(-2 pi i f L nr / c) exp(i (n psi_x + m psi_y)), psi the Gouy phase of the
  traced beam over the space in the direction of travel.
- tilt angles on couplings (gamma = factor * beta, FINESSE 3's factors): mirror p1->p1
  (2 xbeta, -2 ybeta), p2->p2 (2 xbeta, 2 ybeta), p1->p2 (-(1 - n1/n2) xbeta,
  (1 - n1/n2) ybeta), p2->p1 (-(1 - n2/n1) xbeta, -(1 - n2/n1) ybeta); beamsplitter
  front reflections (2 xbeta, -2 cos(alpha) ybeta), back (2 xbeta, 2 cos(alpha') ybeta),
  transmissions as the mirror's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from modesim.constants import C_LIGHT
from modesim.modal.couplings import apply_separable, k_1d
from modesim.model.core import Component
from modesim.trace.network import Edge, split_node
from modesim.trace.tracer import BeamTrace

#: Relative difference of q below which two bases are the same (no coupling matrix).
BASIS_RTOL = 1e-12


@dataclass(frozen=True)
class SeparableCoupling:
    """A coupling matrix K[i, j] = Kx[n_i, n_j] Ky[m_i, m_j] kept as its two 1-D factors.

    Applying it costs O(N^1.5) instead of O(N^2): the amplitudes are laid on the (n, m)
    grid (zero outside the mode set) and transformed as Kx A Ky^T, which restricted to the
    mode set is exactly the truncated 2-D matrix times the vector.
    """

    kx: np.ndarray
    ky: np.ndarray
    modes: np.ndarray

    def apply(self, a: np.ndarray) -> np.ndarray:
        return apply_separable(self.modes, self.kx, self.ky, a)

    def matrix(self) -> np.ndarray:
        """The (N, N) matrix (for the sparse solve of blocks with a coupling inside)."""
        n, m = self.modes[:, 0], self.modes[:, 1]
        return self.kx[np.ix_(n, n)] * self.ky[np.ix_(m, m)]


@dataclass(frozen=True)
class EdgeOperator:
    """s(f) * D @ (d * a): ``scalar`` (F,) complex over frequencies, ``diag`` (N,) or
    None, ``dense`` a :class:`SeparableCoupling` or None. For a modulator edge
    ``scalar`` is all ones and the sideband factors live in the frequency plan."""

    scalar: np.ndarray
    diag: np.ndarray | None
    dense: SeparableCoupling | None

    def base(self, a: np.ndarray) -> np.ndarray:
        """D @ (d * a): the frequency-independent part."""
        v = a if self.diag is None else self.diag * a
        if self.dense is not None:
            v = self.dense.apply(v)
        return v

    def apply(self, f_index: int, a: np.ndarray) -> np.ndarray:
        return self.scalar[f_index] * self.base(a)


def _tilts(comp: Component, edge: Edge, nr_sides: tuple[float, float]) -> tuple[float, float]:
    """Tilt angles (gamma_x, gamma_y) in rad this coupling applies (FINESSE 3 factors).

    ``nr_sides`` = (index on the p1/p2 side, index on the p3/p4 side) of a beamsplitter."""
    xb = float(comp.params.get("xbeta", 0.0) or 0.0)
    yb = float(comp.params.get("ybeta", 0.0) or 0.0)
    if xb == 0.0 and yb == 0.0:
        return 0.0, 0.0
    p_in = split_node(edge.source)[1]
    p_out = split_node(edge.target)[1]
    n1, n2 = edge.nr_source, edge.nr_target
    if comp.kind == "mirror":
        if edge.kind == "reflection":
            return (2 * xb, -2 * yb) if p_in == "p1" else (2 * xb, 2 * yb)
        if p_in == "p1":
            return -(1 - n1 / n2) * xb, (1 - n1 / n2) * yb
        return -(1 - n1 / n2) * xb, -(1 - n1 / n2) * yb
    if comp.kind == "beamsplitter":
        alpha = np.deg2rad(float(comp.params.get("alpha", 0.0)))
        if edge.kind == "reflection":
            if p_in in ("p1", "p2"):
                return 2 * xb, -2 * np.cos(alpha) * yb
            # Back surface: the angle in the back medium (Snell), as FINESSE 3.
            n_front, n_back = nr_sides
            alpha2 = np.arcsin(np.clip(n_front / n_back * np.sin(alpha), -1.0, 1.0))
            return 2 * xb, 2 * np.cos(alpha2) * yb
        if p_in in ("p1", "p2") and p_out in ("p3", "p4"):
            return -(1 - n1 / n2) * xb, (1 - n1 / n2) * yb
        return -(1 - n1 / n2) * xb, -(1 - n1 / n2) * yb
    return 0.0, 0.0


def _tuning(comp: Component, edge: Edge, offsets: np.ndarray, f0: float) -> np.ndarray:
    """The reflection tuning phase factor exp(+-2i phi_f [cos alpha]) over frequencies."""
    phi = np.deg2rad(float(comp.params.get("phi", 0.0)))
    if phi == 0.0:
        return np.ones_like(offsets, dtype=complex)
    phi_f = phi * (f0 + offsets) / f0
    p_in = split_node(edge.source)[1]
    if comp.kind == "mirror":
        sign = 1.0 if p_in == "p1" else -1.0
        return np.exp(2j * sign * phi_f)
    alpha = np.deg2rad(float(comp.params.get("alpha", 0.0)))
    sign = 1.0 if p_in in ("p1", "p2") else -1.0
    return np.exp(2j * sign * phi_f * np.cos(alpha))


def edge_operator(
    edge: Edge,
    comp: Component,
    trace: BeamTrace | None,
    modes: np.ndarray,
    offsets: np.ndarray,
    lambda0: float,
    parity: np.ndarray,
) -> EdgeOperator:
    """The operator of ``edge`` (owned by ``comp``) at this parameter point.

    ``trace`` None means a plane-wave model (HG00 only, no beam): no Gouy phases and no
    basis changes. ``parity`` is (-1)^n over the mode list.
    """
    f0 = C_LIGHT / lambda0
    n_f = len(offsets)
    diag = None
    if edge.kind == "space":
        L = float(comp.params["L"])
        nr = float(comp.params.get("nr", 1.0))
        scalar = np.exp(-2j * np.pi * offsets * L * nr / C_LIGHT)
        if trace is not None:
            gx, gy = trace.space_gouy[(edge.source, edge.target)]
            diag = np.exp(1j * (modes[:, 0] * gx + modes[:, 1] * gy))
    elif edge.kind == "reflection":
        r = np.sqrt(float(comp.params["R"]))
        scalar = r * _tuning(comp, edge, offsets, f0)
    elif edge.kind == "transmission":
        t = np.sqrt(float(comp.params["T"]))
        scalar = np.full(n_f, 1j * t)
    else:  # pass-through: lens, alens, nothing, dbs, modulator
        scalar = np.ones(n_f, dtype=complex)

    dense = None
    if trace is not None:
        nr_sides = (
            trace.nr.get(f"{comp.name}.p1.i", 1.0),
            trace.nr.get(f"{comp.name}.p3.i", trace.nr.get(f"{comp.name}.p1.i", 1.0)),
        )
        gamma_x, gamma_y = _tilts(comp, edge, nr_sides)
        qx1, qy1 = trace.propagate(edge)
        qx2, qy2 = trace.qx[edge.target], trace.qy[edge.target]
        same_x = gamma_x == 0.0 and abs(qx1 - qx2) <= BASIS_RTOL * abs(qx2)
        same_y = gamma_y == 0.0 and abs(qy1 - qy2) <= BASIS_RTOL * abs(qy2)
        if not (same_x and same_y):
            n, m = modes[:, 0], modes[:, 1]
            nx, ny = int(n.max()), int(m.max())
            nr = edge.nr_target
            kx = (
                np.eye(nx + 1, dtype=complex)
                if same_x
                else k_1d(nx, qx1, qx2, lambda0, nr, gamma_x)
            )
            ky = (
                np.eye(ny + 1, dtype=complex)
                if same_y
                else k_1d(ny, qy1, qy2, lambda0, nr, gamma_y)
            )
            if edge.kind == "reflection":
                # The x-parity flip (-1)^n of the output mode, folded into Kx's rows.
                kx = np.where(np.arange(nx + 1) % 2 == 1, -1.0, 1.0)[:, None] * kx
            dense = SeparableCoupling(kx, ky, modes)
    if edge.kind == "reflection" and dense is None:
        diag = parity.astype(complex) if diag is None else diag * parity
    return EdgeOperator(scalar, diag, dense)
