"""Sweep axes as stored in a result: one dimension of the grid, one or more parameters.

An :class:`Axis` is one dimension of a sweep grid. It moves one parameter, or several
parameters together (a *zipped* axis: ``members[0]`` gives the dimension its
coordinate values, the others ride along with the same number of points). Values are
the parameter values that were actually simulated, in the parameter's own units
(for a ``relative`` sweep: nominal value + offset, as FINESSE 3 applies it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

#: Scales an axis may have: linear or logarithmic spacing (a plotting hint for lists).
SCALES = ("lin", "log")


def frozen_array(values: Any, dtype: Any = np.float64) -> np.ndarray:
    """A read-only 1-D copy of ``values`` (so that frozen dataclasses stay frozen)."""
    arr = np.array(values, dtype=dtype, copy=True).reshape(-1)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class AxisParam:
    """One swept parameter: ``param`` the override target (``'ITM.phi'``, ``'g1.w0'``
    or a ``var`` name), ``values`` the simulated values (1-D float64), ``units`` its
    unit string (``''`` when unknown), ``scale`` 'lin' or 'log', ``relative`` whether
    the values were given as offsets from ``nominal``."""

    param: str
    values: np.ndarray
    units: str = ""
    scale: str = "lin"
    relative: bool = False
    nominal: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "values", frozen_array(self.values))
        if self.scale not in SCALES:
            raise ValueError(f"axis scale must be one of {SCALES}, not {self.scale!r}")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, AxisParam):
            return NotImplemented
        return (
            self.param == other.param
            and self.units == other.units
            and self.scale == other.scale
            and self.relative == other.relative
            and self.nominal == other.nominal
            and np.array_equal(self.values, other.values)
        )

    __hash__ = None  # type: ignore[assignment]  # arrays are not hashable


@dataclass(frozen=True, eq=False)
class Axis:
    """One grid dimension named ``name`` (the HDF5/netCDF dimension name), moving every
    parameter of ``members`` together; all members have the same length."""

    name: str
    members: tuple[AxisParam, ...]

    def __post_init__(self) -> None:
        if not self.members:
            raise ValueError(f"axis {self.name!r} has no parameter")
        sizes = {m.values.size for m in self.members}
        if len(sizes) != 1:
            raise ValueError(f"zipped parameters of axis {self.name!r} differ in length")

    @property
    def size(self) -> int:
        """Number of points along this axis."""
        return int(self.members[0].values.size)

    @property
    def values(self) -> np.ndarray:
        """Coordinate values of the dimension (those of the first parameter)."""
        return self.members[0].values

    @property
    def param(self) -> str:
        """The first (coordinate) parameter."""
        return self.members[0].param

    @property
    def units(self) -> str:
        return self.members[0].units

    @property
    def scale(self) -> str:
        return self.members[0].scale

    @property
    def zipped(self) -> bool:
        """True when several parameters move together along this axis."""
        return len(self.members) > 1

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Axis):
            return NotImplemented
        return self.name == other.name and self.members == other.members

    __hash__ = None  # type: ignore[assignment]
