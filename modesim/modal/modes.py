"""Hermite-Gauss mode sets: which (n, m) the simulation carries, in which order.

Semantics and order follow FINESSE 3.0.2 (``Model.modes`` / ``finesse.utilities.homs``),
verified against ``model.homs`` in tests/modal/test_modes.py:

* ``modes(maxtem=N)``: every n + m <= N, by order n + m, then n descending:
  (0,0), (1,0), (0,1), (2,0), (1,1), (0,2), (3,0), ...
* ``modes(even, N)``: those of the maxtem list with n and m both even (same order).
* ``modes(odd, N)``: those with n odd or zero *and* m odd or zero (so HG00, HG10, HG01,
  HG11, HG30, ... are in; FINESSE's definition).
* ``modes(x, N)``: (0,0), (1,0), ..., (N,0);  ``modes(y, N)``: (0,0), (0,1), ..., (0,N).
* an explicit list: kept in the order given (duplicates are an error).
* ``off`` (plane wave): HG00 only.
* ``include=``: the union with the listed modes, after which the *whole* set is sorted
  lexicographically by (n, m) -- FINESSE 3 does this (``np.unique``), so e.g.
  ``modes(maxtem=2, include=[[3,1]])`` is (0,0),(0,1),(0,2),(1,0),(1,1),(2,0),(3,1).
* ``remove=``: the listed modes are deleted, the order of the rest is kept; modes that are
  not present are ignored.

Modes are (n, m) with n the x (tangential) index and m the y (sagittal) index.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from modesim.errors import ModesimError, SourcePos, did_you_mean
from modesim.model.core import ModeSelection

#: Mode-selection kinds understood by :func:`make_modes`.
KINDS = ("off", "maxtem", "even", "odd", "x", "y", "list")


def all_modes(maxtem: int) -> np.ndarray:
    """Every (n, m) with n + m <= maxtem, in FINESSE 3's order (by order, then n descending).

    Returns an int64 array of shape ((maxtem + 1)(maxtem + 2) / 2, 2). Vectorised: the
    index i of order N = n + m runs through N(N+1)/2 .. N(N+1)/2 + N with m = i - N(N+1)/2.
    """
    if maxtem < 0:
        raise ValueError(f"maxtem must be >= 0, got {maxtem}")
    orders = np.arange(maxtem + 1, dtype=np.int64)
    order = np.repeat(orders, orders + 1)
    start = order * (order + 1) // 2
    m = np.arange(order.size, dtype=np.int64) - start
    return np.stack((order - m, m), axis=1)


def _check_maxtem(maxtem: object, pos: SourcePos | None) -> int:
    if isinstance(maxtem, bool) or not isinstance(maxtem, (int, np.integer, float)):
        raise ModesimError.at(
            f"maxtem must be a non-negative integer, got {maxtem!r}",
            pos,
            "write e.g. modes(maxtem=4)",
        )
    if isinstance(maxtem, float) and not maxtem.is_integer():
        raise ModesimError.at(
            f"maxtem must be a non-negative integer, got {maxtem!r}", pos, "use a whole number"
        )
    value = int(maxtem)
    if value < 0:
        raise ModesimError.at(
            f"maxtem must be a non-negative integer, got {value}", pos, "use maxtem >= 0"
        )
    return value


def _parse_mode(item: object, what: str, pos: SourcePos | None) -> tuple[int, int]:
    """One (n, m) from a pair of integers or a two-digit string such as '31' (FINESSE)."""
    hint = "give modes as [n, m] pairs of non-negative integers, e.g. [[2, 0], [0, 2]]"
    if isinstance(item, str):
        if len(item) == 2 and item.isdigit():
            return int(item[0]), int(item[1])
        raise ModesimError.at(f"{what}: cannot read mode {item!r}", pos, hint)
    n: Any
    m: Any
    try:
        n, m = item  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ModesimError.at(f"{what}: cannot read mode {item!r}", pos, hint) from None
    out = []
    for v in (n, m):
        not_int = isinstance(v, bool) or not isinstance(v, (int, np.integer, float))
        if not_int or (isinstance(v, float) and not v.is_integer()):
            msg = f"{what}: mode index {v!r} in {item!r} is not an integer"
            raise ModesimError.at(msg, pos, hint)
        if v < 0:
            raise ModesimError.at(f"{what}: mode index {v!r} in {item!r} is negative", pos, hint)
        out.append(int(v))
    return out[0], out[1]


def _parse_modes(items: Iterable[object], what: str, pos: SourcePos | None) -> np.ndarray:
    pairs = [_parse_mode(it, what, pos) for it in items]
    return np.array(pairs, dtype=np.int64).reshape(-1, 2)


def _keys(modes: np.ndarray, width: int) -> np.ndarray:
    """A unique integer key per (n, m) for set operations (n * width + m)."""
    return modes[:, 0] * width + modes[:, 1]


def make_modes(selection: ModeSelection, pos: SourcePos | None = None) -> np.ndarray:
    """The mode list (int64 array (N_modes, 2) of (n, m)) of a ``modes(...)`` command.

    Follows FINESSE 3.0.2 exactly, including its ordering rules (module docstring).
    ``pos`` is the position of the command, used in errors. Raises ModesimError for an
    unknown kind, an invalid maxtem, malformed or duplicated modes, or an empty result.
    """
    kind = selection.kind
    if kind not in KINDS:
        raise ModesimError.at(
            f"unknown mode selection {kind!r}",
            pos,
            did_you_mean(kind, KINDS) or f"use one of: {', '.join(KINDS)}",
        )
    if kind == "off":
        modes = np.zeros((1, 2), dtype=np.int64)
    elif kind == "list":
        modes = _parse_modes(selection.explicit, "modes", pos)
        if modes.shape[0] == 0:
            raise ModesimError.at(
                "the explicit mode list is empty", pos, "list at least one mode, e.g. [[0, 0]]"
            )
        width = int(modes.max()) + 1
        keys = _keys(modes, width)
        uniq, counts = np.unique(keys, return_counts=True)
        if np.any(counts > 1):
            dup = [(int(k // width), int(k % width)) for k in uniq[counts > 1]]
            raise ModesimError.at(
                f"modes listed more than once: {dup}", pos, "list each (n, m) only once"
            )
    else:
        maxtem = _check_maxtem(selection.maxtem, pos)
        modes = all_modes(maxtem)
        n, m = modes[:, 0], modes[:, 1]
        if kind == "even":
            modes = modes[(n % 2 == 0) & (m % 2 == 0)]
        elif kind == "odd":
            modes = modes[((n % 2 == 1) | (n == 0)) & ((m % 2 == 1) | (m == 0))]
        elif kind == "x":
            modes = modes[m == 0]
        elif kind == "y":
            modes = modes[n == 0]

    if selection.include:
        extra = _parse_modes(selection.include, "include", pos)
        both = np.concatenate((modes, extra))
        # FINESSE 3 merges with np.unique(axis=0): the result is sorted by (n, m).
        modes = np.unique(both, axis=0)
    if selection.remove:
        drop = _parse_modes(selection.remove, "remove", pos)
        width = int(max(modes.max(), drop.max())) + 1
        modes = modes[~np.isin(_keys(modes, width), _keys(drop, width))]
    if modes.shape[0] == 0:
        raise ModesimError.at(
            "the mode selection leaves no modes", pos, "do not remove every mode (keep HG00)"
        )
    return np.ascontiguousarray(modes, dtype=np.int64)


@dataclass(frozen=True)
class ModeIndex:
    """A mode list with an O(1) lookup (n, m) -> position.

    ``modes`` is the (N, 2) int64 array (read-only); ``table[n, m]`` is the position of
    (n, m) or -1, for 0 <= n <= max_n, 0 <= m <= max_m.
    """

    modes: np.ndarray
    table: np.ndarray

    @classmethod
    def from_modes(cls, modes: np.ndarray | Sequence[Sequence[int]]) -> ModeIndex:
        """Build the lookup table of a mode list (each (n, m) at most once)."""
        arr = np.array(modes, dtype=np.int64).reshape(-1, 2)
        if arr.size and arr.min() < 0:
            raise ValueError("mode indices must be >= 0")
        shape = (int(arr[:, 0].max()) + 1, int(arr[:, 1].max()) + 1) if arr.size else (0, 0)
        table = np.full(shape, -1, dtype=np.int64)
        table[arr[:, 0], arr[:, 1]] = np.arange(arr.shape[0], dtype=np.int64)
        if arr.shape[0] and np.count_nonzero(table >= 0) != arr.shape[0]:
            raise ValueError("mode list has repeated (n, m)")
        arr.flags.writeable = False
        table.flags.writeable = False
        return cls(arr, table)

    @classmethod
    def from_selection(cls, selection: ModeSelection, pos: SourcePos | None = None) -> ModeIndex:
        """The lookup of :func:`make_modes` (selection)."""
        return cls.from_modes(make_modes(selection, pos))

    def __len__(self) -> int:
        return int(self.modes.shape[0])

    @property
    def max_n(self) -> int:
        """Largest x index present."""
        return int(self.modes[:, 0].max())

    @property
    def max_m(self) -> int:
        """Largest y index present."""
        return int(self.modes[:, 1].max())

    @property
    def max_order(self) -> int:
        """Largest n + m present."""
        return int((self.modes[:, 0] + self.modes[:, 1]).max())

    def __contains__(self, nm: object) -> bool:
        n: Any
        m: Any
        try:
            n, m = nm  # type: ignore[misc]
            n, m = int(n), int(m)
        except (TypeError, ValueError):
            return False
        inside = 0 <= n < self.table.shape[0] and 0 <= m < self.table.shape[1]
        return inside and bool(self.table[n, m] >= 0)

    def index(self, n: int, m: int) -> int:
        """Position of mode (n, m); KeyError if it is not in the set."""
        if (n, m) not in self:
            raise KeyError((n, m))
        return int(self.table[n, m])

    def indices(self, nm: np.ndarray | Sequence[Sequence[int]]) -> np.ndarray:
        """Positions of many (n, m) rows at once (int64; -1 where a mode is absent)."""
        arr = np.asarray(nm, dtype=np.int64).reshape(-1, 2)
        n, m = arr[:, 0], arr[:, 1]
        ok = (n >= 0) & (m >= 0) & (n < self.table.shape[0]) & (m < self.table.shape[1])
        out = np.full(arr.shape[0], -1, dtype=np.int64)
        out[ok] = self.table[n[ok], m[ok]]
        return out
