"""The sweep grid: the outer product of the axes, its points and its chunks.

Points are numbered in C order (the last axis varies fastest), the order in which
they are computed and stored. A chunk is a contiguous range of point numbers; chunk
boundaries depend only on the grid and the chunk size, never on the number of
workers or on what a resumed run still has to do, so every point is always computed
in the same company (and gives the same bits).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from modesim.results.axes import Axis
from modesim.scalar_sweep import PointColumns


@dataclass(frozen=True)
class Chunk:
    """Points ``start`` .. ``stop - 1`` (flat C-order numbers) of the grid; chunk
    number ``index``."""

    index: int
    start: int
    stop: int

    @property
    def size(self) -> int:
        return self.stop - self.start


@dataclass(frozen=True, eq=False)
class Grid:
    """The outer product of ``axes`` (a single point when there are none)."""

    axes: tuple[Axis, ...]

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(a.size for a in self.axes)

    @property
    def size(self) -> int:
        """Number of points (1 for no axes)."""
        return int(np.prod(self.shape, dtype=np.int64))

    @property
    def params(self) -> tuple[str, ...]:
        """Every swept parameter, axis by axis."""
        return tuple(m.param for a in self.axes for m in a.members)

    def indices(self, start: int, stop: int) -> tuple[np.ndarray, ...]:
        """Per-axis indices of points ``start .. stop - 1`` (C order)."""
        flat = np.arange(start, stop, dtype=np.int64)
        if not self.axes:
            return ()
        return np.unravel_index(flat, self.shape)

    def points(self, start: int, stop: int) -> Sequence[Mapping[str, float]]:
        """The parameter values of points ``start .. stop - 1``, one mapping of
        target -> value per point (``{}`` for the single point of no axes), kept as
        columns (:class:`~modesim.scalar_sweep.PointColumns`)."""
        if not 0 <= start <= stop <= self.size:
            raise IndexError(f"points {start}..{stop} outside a grid of {self.size}")
        idx = self.indices(start, stop)
        columns = {}
        for i, axis in enumerate(self.axes):
            for m in axis.members:
                columns[m.param] = m.values[idx[i]].tolist()
        if not columns:
            return [{} for _ in range(stop - start)]
        return PointColumns(columns, stop - start)

    def chunks(self, chunk_size: int) -> tuple[Chunk, ...]:
        """The grid cut into consecutive chunks of ``chunk_size`` points (the last
        one shorter)."""
        if chunk_size < 1:
            raise ValueError("chunk_size must be >= 1")
        return tuple(
            Chunk(i, start, min(start + chunk_size, self.size))
            for i, start in enumerate(range(0, self.size, chunk_size))
        )


def default_chunk_size(n_points: int) -> int:
    """Points per chunk when none is asked for: about 20 chunks (for a progress bar
    and for checkpoints), at least 64 points (a chunk that changes only amplitudes is
    solved as one batch, whose set-up is paid once per chunk), at most 512 (bounded
    memory per chunk)."""
    return int(min(512, max(64, -(-n_points // 20))))
