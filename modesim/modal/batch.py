"""The modal solve for many parameter points at once, when only scalars differ.

A sweep of a tuning, a power, a laser phase or a modulation index leaves the beam trace,
the mode couplings D and the per-mode phases d of every edge as they are: only the
scalar amplitudes s_e(f) of some edges, the modulators' sideband factors and the laser
vectors change from point to point. The network equations of
:mod:`modesim.modal.solver` are then solved for all P points of a chunk together, block
by block in the same topological order, with a leading point axis on every array:

- a block without internal edges is a sum of known terms;
- a mode-diagonal block (a cavity in its own eigenbasis) is one n x n system per mode
  and point, (P, N, n, n), solved by one batched dense solve;
- a block with a dense coupling inside that is a single cycle s_0 -> s_1 -> ... -> s_0
  (a misaligned or internally mismatched cavity) is reduced to its round trip at s_0:
  with E_i = c_i(p) B_i the edges of the cycle (B_i = D_i diag(d_i) fixed, c_i(p) the
  scalar at point p),

      a_0 = C(p) M0 a_0 + y(p),   M0 = B_{k-1} ... B_0,   C(p) = c_{k-1}(p) ... c_0(p),

  y(p) the incoming fields carried to s_0; M0 is formed once for the chunk and
  (I - C(p) M0) solved for every point through the Schur form of M0
  (:func:`solve_scaled`), after which the other states of the cycle follow by
  propagation. This is exact: the same equations as the
  sparse LU over nodes x modes, n times smaller;
- any other block (several coupled loops with a dense coupling inside) is factorised
  once, for the first point, by a sparse LU over (state, mode), and the other points'
  scalar changes are a low-rank update of it (Woodbury; see :func:`_low_rank`).

Memory: the batched systems are processed in slices whose matrices take at most
``MAX_BATCH_BYTES``, so a chunk of any size stays within a fixed budget.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from modesim.modal.scattering import EdgeOperator
from modesim.modal.solver import Block, StateEdge, Structure

__all__ = ["MAX_BATCH_BYTES", "solve_batch"]

#: Largest size (bytes) of the batched matrices of one slice of points.
MAX_BATCH_BYTES = 64 * 2**20


def _as_batch(x: np.ndarray | complex, n_points: int) -> np.ndarray:
    """``x`` with a leading point axis of length 1 or ``n_points``."""
    a = np.asarray(x)
    if a.ndim == 0 or a.shape[0] != n_points:
        return a[None, ...]
    return a


class _Batch:
    """The per-point scalars of one chunk: c(state edge) as (P,) or (1,) arrays."""

    def __init__(
        self,
        structure: Structure,
        operators: Sequence[EdgeOperator],
        scalars: Mapping[int, np.ndarray],
        modulator_factors: Mapping[int, np.ndarray | complex],
        n_points: int,
    ) -> None:
        self.edges = structure.edges
        self.operators = operators
        self.scalars = scalars
        self.factors = modulator_factors
        self.P = n_points

    def coefficient(self, se: StateEdge) -> np.ndarray:
        """s_e(f_src) times the sideband factor, shape (P,) or (1,)."""
        s = self.scalars.get(se.edge)
        c = (
            s[:, se.f_src]
            if s is not None
            else np.asarray([self.operators[se.edge].scalar[se.f_src]])
        )
        if se.link >= 0:
            c = c * _as_batch(self.factors[se.link], self.P)
        return c

    def reference(self, se: StateEdge) -> complex:
        """The coefficient of ``se`` in ``operators`` (the reference point)."""
        c = complex(self.operators[se.edge].scalar[se.f_src])
        if se.link >= 0:
            c *= complex(np.asarray(self.factors[se.link]).reshape(-1)[0])
        return c

    def varies(self, se: StateEdge) -> bool:
        """Whether the coefficient of ``se`` differs between the points."""
        return se.edge in self.scalars

    def base(self, edge: int, a: np.ndarray) -> np.ndarray:
        """D (d a) of network edge ``edge`` for amplitudes ``a`` of shape (P, N)."""
        op = self.operators[edge]
        v = a if op.diag is None else a * op.diag[None, :]
        if op.dense is not None:
            v = op.dense.apply(v.T).T
        return v

    def matrix(self, edge: int, n_modes: int) -> np.ndarray:
        """B = D diag(d) of network edge ``edge`` as an (N, N) matrix."""
        op = self.operators[edge]
        m = op.dense.matrix() if op.dense is not None else np.eye(n_modes, dtype=complex)
        if op.diag is not None:
            m = m * op.diag[None, :]
        return m


def solve_batch(
    structure: Structure,
    operators: Sequence[EdgeOperator],
    scalars: Mapping[int, np.ndarray],
    modulator_factors: Mapping[int, np.ndarray | complex],
    source_vectors: Mapping[str, np.ndarray],
    n_modes: int,
    n_points: int,
    cache: dict[Any, Any] | None = None,
) -> np.ndarray:
    """Amplitudes (P, n_reachable, N) of every reachable state at ``n_points`` points.

    ``operators[e]`` are the edge operators of one point (their diagonal and dense parts
    are shared by all points); ``scalars[e]`` the (P, F) scalar amplitudes of the edges
    whose scalars differ between points (the others keep ``operators[e].scalar``);
    ``modulator_factors[link]`` a number or a (P,) array; ``source_vectors[laser]`` an
    (N,) or (P, N) array. ``cache`` keeps what depends only on ``operators`` (block
    factorisations, Schur forms): pass the same dict with the same operators, e.g. for
    every chunk of one sweep.
    """
    cache = {} if cache is None else cache
    P = n_points
    batch = _Batch(structure, operators, scalars, modulator_factors, P)
    row = structure.row
    edges = structure.edges
    values = np.zeros((P, len(structure.reachable), n_modes), dtype=complex)
    src_of = {s: _as_batch(source_vectors[name], P) for s, name in structure.sources}
    for block in structure.blocks:
        local = {s: i for i, s in enumerate(block.states)}
        rhs = np.zeros((P, len(local), n_modes), dtype=complex)
        for s in block.states:
            if s in src_of:
                rhs[:, local[s]] += src_of[s]
        base_cache: dict[tuple[int, int], np.ndarray] = {}
        for k in block.incoming:
            se = edges[k]
            key = (se.edge, se.src)
            v = base_cache.get(key)
            if v is None:
                v = base_cache[key] = batch.base(se.edge, values[:, row[se.src]])
            rhs[:, local[se.dst]] += batch.coefficient(se)[:, None] * v
        if not block.inner:
            x = rhs
        elif not any(operators[edges[k].edge].dense is not None for k in block.inner):
            cycle = _cycle(block, edges, local)
            if cycle is not None:
                x = _round_trip_diagonal(cycle, local, batch, rhs, n_modes)
            else:
                x = _diagonal(block, local, batch, rhs, n_modes)
        else:
            cycle = _cycle(block, edges, local)
            if cycle is not None:
                x = _round_trip(cycle, local, batch, rhs, n_modes, cache)
            else:
                x = _low_rank(block, local, batch, rhs, n_modes, cache)
        for s, i in local.items():
            values[:, row[s]] = x[:, i]
    return values


def _slices(n_points: int, bytes_per_point: int) -> list[slice]:
    step = max(1, MAX_BATCH_BYTES // max(1, bytes_per_point))
    return [slice(i, min(i + step, n_points)) for i in range(0, n_points, step)]


def _diagonal(
    block: Block, local: Mapping[int, int], batch: _Batch, rhs: np.ndarray, n_modes: int
) -> np.ndarray:
    """One n x n system per mode and point: (I - B) x = rhs with B mode-diagonal."""
    n = len(local)
    P = rhs.shape[0]
    x = np.empty_like(rhs)
    coeffs = [(local[batch.edges[k].dst], local[batch.edges[k].src], k) for k in block.inner]
    diags = {}
    for _, _, k in coeffs:
        op = batch.operators[batch.edges[k].edge]
        diags[k] = np.ones(n_modes) if op.diag is None else op.diag
    for sl in _slices(P, n_modes * n * n * 16):
        m = sl.stop - sl.start
        mat = np.zeros((m, n_modes, n, n), dtype=complex)
        idx = np.arange(n)
        mat[:, :, idx, idx] = 1.0
        for i, j, k in coeffs:
            c = batch.coefficient(batch.edges[k])
            c = c[sl] if c.shape[0] > 1 else c
            mat[:, :, i, j] -= c[:, None] * diags[k][None, :]
        b = np.swapaxes(rhs[sl], 1, 2)[..., None]  # (m, N, n, 1)
        x[sl] = np.swapaxes(np.linalg.solve(mat, b)[..., 0], 1, 2)
    return x


def _round_trip_diagonal(
    cycle: list[int], local: Mapping[int, int], batch: _Batch, rhs: np.ndarray, n_modes: int
) -> np.ndarray:
    """A single-cycle, mode-diagonal block (a cavity in its eigenbasis): its round trip at
    the first state is diagonal, a_0 = y / (1 - C(p) m0) mode by mode."""
    P = rhs.shape[0]
    ses = [batch.edges[k] for k in cycle]
    diags = []
    for se in ses:
        op = batch.operators[se.edge]
        diags.append(np.ones(n_modes, complex) if op.diag is None else op.diag)
    coef = [np.broadcast_to(batch.coefficient(se), (P,)) for se in ses]
    m0 = np.ones(n_modes, dtype=complex)
    for d in diags:
        m0 = m0 * d
    c_total = np.ones(P, dtype=complex)
    for c in coef:
        c_total = c_total * c
    states = [se.src for se in ses]
    b_at = [rhs[:, local[s]] for s in states]
    v = np.zeros((P, n_modes), dtype=complex)
    for i in range(1, len(ses)):
        v = coef[i - 1][:, None] * (v * diags[i - 1]) + b_at[i]
    y = coef[-1][:, None] * (v * diags[-1]) + b_at[0]
    a = y / (1.0 - c_total[:, None] * m0[None, :])
    x = np.empty_like(rhs)
    x[:, local[states[0]]] = a
    for i in range(1, len(ses)):
        a = coef[i - 1][:, None] * (a * diags[i - 1]) + b_at[i]
        x[:, local[states[i]]] = a
    return x


def _cycle(block: Block, edges: Sequence[StateEdge], local: Mapping[int, int]) -> list[int] | None:
    """The block's internal state edges in cycle order from its first state, when the
    block is one simple cycle (each state has one internal edge in and one out)."""
    out: dict[int, int] = {}
    indeg: dict[int, int] = {}
    for k in block.inner:
        se = edges[k]
        if se.src in out:
            return None
        out[se.src] = k
        indeg[se.dst] = indeg.get(se.dst, 0) + 1
    if len(out) != len(local) or any(v != 1 for v in indeg.values()):
        return None
    start = block.states[0]
    order = []
    s = start
    for _ in range(len(local)):
        k = out[s]
        order.append(k)
        s = edges[k].dst
    return order if s == start else None


def schur_form(m0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, Q) with M0 = Q T Q^H, Q unitary and T upper triangular (complex Schur)."""
    from scipy.linalg import schur

    t, q = schur(m0.astype(complex), output="complex")
    return t, q


def solve_scaled(
    m0: np.ndarray, c: np.ndarray, y: np.ndarray, form: tuple[np.ndarray, np.ndarray] | None = None
) -> np.ndarray:
    """x_p = (I - c_p M0)^{-1} y_p for every point p: M0 (N, N) fixed, c (P,), y (P, N).

    The complex Schur form M0 = Q T Q^H (Q unitary, T upper triangular; backward
    stable; ``form`` if already computed) is computed once; each point is then a
    triangular solve of (I - c_p T) s = Q^H y_p, done for all points together row by
    row (O(N^2) per point), and x_p = Q s."""
    t, q = schur_form(m0) if form is None else form
    b = (y @ q.conj()).T  # (N, P): Q^H y_p as columns
    n = t.shape[0]
    s = np.zeros_like(b)
    for i in range(n - 1, -1, -1):
        acc = b[i] + c * (t[i, i + 1 :] @ s[i + 1 :])
        s[i] = acc / (1.0 - c * t[i, i])
    return (q @ s).T


def _round_trip(
    cycle: list[int],
    local: Mapping[int, int],
    batch: _Batch,
    rhs: np.ndarray,
    n_modes: int,
    cache: dict[Any, Any],
) -> np.ndarray:
    """Solve a single-cycle block through its round trip at its first state."""
    P = rhs.shape[0]
    edges = batch.edges
    ses = [edges[k] for k in cycle]
    key = ("round trip", tuple(cycle))
    hit = cache.get(key)
    if hit is None:
        mats = [batch.matrix(se.edge, n_modes) for se in ses]
        m0 = np.eye(n_modes, dtype=complex)
        for b in mats:
            m0 = b @ m0
        hit = cache[key] = (mats, m0, schur_form(m0))
    mats, m0, form = hit
    coef = [np.broadcast_to(batch.coefficient(se), (P,)) for se in ses]
    c_total = np.ones(P, dtype=complex)
    for c in coef:
        c_total = c_total * c
    states = [se.src for se in ses]  # s_0, s_1, ..., s_{k-1}
    b_at = [rhs[:, local[s]] for s in states]
    # y = b_0 + E_{k-1}(b_{k-1} + E_{k-2}(... (b_1) ...)): the incoming fields carried to s_0.
    v = np.zeros((P, n_modes), dtype=complex)
    for i in range(1, len(ses)):
        v = coef[i - 1][:, None] * (v @ mats[i - 1].T) + b_at[i]
    y = coef[-1][:, None] * (v @ mats[-1].T) + b_at[0]
    a0 = solve_scaled(m0, c_total, y, form)
    x = np.empty_like(rhs)
    x[:, local[states[0]]] = a0
    a = a0
    for i in range(1, len(ses)):
        a = coef[i - 1][:, None] * (a @ mats[i - 1].T) + b_at[i]
        x[:, local[states[i]]] = a
    return x


def _low_rank(
    block: Block,
    local: Mapping[int, int],
    batch: _Batch,
    rhs: np.ndarray,
    n_modes: int,
    cache: dict[Any, Any],
) -> np.ndarray:
    """Several coupled loops with a dense coupling inside: the system of the reference
    point (the coefficients of ``operators``), A = I - B(ref), factorised once by a sparse
    LU over (state, mode), and each point's change of the varying edges' scalars as a
    low-rank update of it (Woodbury):

        I - B(p) = A - U D(p) V,   D(p) = diag(c_e(p) - c_e(ref)) over the k varying edges,
        x_p = z_p + H D(p) t_p,    z_p = A^-1 r_p,  H = A^-1 U,  (I - G D(p)) t_p = V z_p,

    with U the varying edges' matrices placed at their target states, V the selection of
    their source states and G = V H (kN x kN). One varying edge: D(p) = d_p I and the
    small systems are solved through G's Schur form (:func:`solve_scaled`). Everything
    but z, D and t depends on the reference alone and is kept in ``cache``."""
    n = len(local)
    P = rhs.shape[0]
    N = n_modes
    edges = batch.edges
    key = ("low rank", block.states)
    hit = cache.get(key)
    if hit is None:
        rows, cols, vals = [np.arange(n * N)], [np.arange(n * N)], [np.ones(n * N, complex)]
        varying = []
        for k in block.inner:
            se = edges[k]
            m = batch.matrix(se.edge, N)
            rr, cc = np.nonzero(m)
            i, j = local[se.dst], local[se.src]
            rows.append(i * N + rr)
            cols.append(j * N + cc)
            vals.append(-batch.reference(se) * m[rr, cc])
            if batch.varies(se):
                varying.append((k, i, j, m))
        a = sp.csc_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
            shape=(n * N,) * 2,
        )
        solver = splu(a).solve
        extra = None
        if varying:
            u = np.zeros((n * N, len(varying) * N), dtype=complex)
            for col, (_k, i, _j, m) in enumerate(varying):
                u[i * N : (i + 1) * N, col * N : (col + 1) * N] = m
            h = solver(u)  # (nN, kN)
            src_rows = np.concatenate([np.arange(j * N, (j + 1) * N) for _k, _i, j, _m in varying])
            g = h[src_rows]  # (kN, kN)
            form = schur_form(g) if len(varying) == 1 else None
            extra = (tuple(k for k, *_ in varying), h, src_rows, g, form)
        hit = cache[key] = (solver, extra)
    solver, extra = hit
    flat = rhs.reshape(P, n * N)
    if P > 1 and np.array_equal(flat, np.broadcast_to(flat[:1], flat.shape)):
        # The same light arrives at every point (the swept edges are inside the block):
        # one solve serves them all.
        z = np.repeat(solver(np.ascontiguousarray(flat[0])[:, None]), P, axis=1)
    else:
        z = solver(np.ascontiguousarray(flat.T))  # (nN, P)
    if extra is not None:
        ks, h, src_rows, g, form = extra
        deltas = np.stack(
            [
                np.broadcast_to(batch.coefficient(edges[k]) - batch.reference(edges[k]), (P,))
                for k in ks
            ],
            axis=1,
        )  # (P, k)
        w = z[src_rows].T  # (P, kN)
        if form is not None:
            t = solve_scaled(g, deltas[:, 0], w, form)
        else:
            dfull = np.repeat(deltas, N, axis=1)  # (P, kN)
            mats = np.eye(len(ks) * N, dtype=complex)[None] - g[None] * dfull[:, None, :]
            t = np.linalg.solve(mats, w[..., None])[..., 0]
        z = z + h @ (np.repeat(deltas, N, axis=1) * t).T
    return np.asarray(z.T.reshape(P, n, N))
