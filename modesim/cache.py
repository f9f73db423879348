"""A least-recently-used cache bounded by the bytes of what it holds.

The simulation keeps edge operators and block factorisations between sweep points; a
sweep that changes them at every point must not grow without bound, whatever its
number of points. Entries are evicted oldest-used first once their total estimated size
passes the budget; an entry larger than the whole budget is not kept at all.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Hashable
from typing import Any, Generic, TypeVar

import numpy as np

__all__ = ["ByteLRU", "nbytes"]

V = TypeVar("V")


def nbytes(obj: Any) -> int:
    """An estimate of the memory ``obj`` holds: numpy arrays by their buffers, scipy
    sparse matrices and SuperLU factors by their non-zeros, containers recursively."""
    if isinstance(obj, np.ndarray):
        return int(obj.nbytes)
    if hasattr(obj, "nbytes"):  # SizedSolver and similar
        return int(obj.nbytes)
    if hasattr(obj, "perm_c") and hasattr(obj, "nnz"):  # scipy SuperLU (see modal/solver.py)
        return 64 * int(obj.nnz) + 8 * int(obj.shape[0])
    if isinstance(obj, tuple | list):
        return 64 + sum(nbytes(o) for o in obj)
    if hasattr(obj, "__dict__"):
        return 64 + sum(nbytes(v) for v in vars(obj).values())
    return 64


class ByteLRU(Generic[V]):
    """A mapping of at most ``budget`` bytes (by :func:`nbytes`), evicting the least
    recently used entries first."""

    def __init__(self, budget: int) -> None:
        self.budget = int(budget)
        self.size = 0
        #: How many entries were ever stored (a count of the work the cache saved).
        self.puts = 0
        self._data: OrderedDict[Hashable, tuple[V, int]] = OrderedDict()

    def __len__(self) -> int:
        return len(self._data)

    def __contains__(self, key: Hashable) -> bool:
        return key in self._data

    def get(self, key: Hashable, default: V | None = None) -> V | None:
        hit = self._data.get(key)
        if hit is None:
            return default
        self._data.move_to_end(key)
        return hit[0]

    def put(self, key: Hashable, value: V, size: int | None = None) -> None:
        """Keep ``value`` under ``key`` (its size estimated unless given)."""
        size = nbytes(value) if size is None else int(size)
        old = self._data.pop(key, None)
        if old is not None:
            self.size -= old[1]
        if size > self.budget:
            self.puts += 1
            return
        self.puts += 1
        self._data[key] = (value, size)
        self.size += size
        while self.size > self.budget:
            _, (_, s) = self._data.popitem(last=False)
            self.size -= s

    def clear(self) -> None:
        self._data.clear()
        self.size = 0
