"""Results: the :class:`Result` object and the versioned HDF5 schema (writer, reader).

See README.md, "The result file", for the file layout.
"""

from modesim.results.axes import Axis, AxisParam
from modesim.results.hdf5 import SCHEMA, SCHEMA_VERSION, read_result, write_result
from modesim.results.result import OutputInfo, Result, RunInfo, SweepState

__all__ = [
    "SCHEMA",
    "SCHEMA_VERSION",
    "Axis",
    "AxisParam",
    "OutputInfo",
    "Result",
    "RunInfo",
    "SweepState",
    "read_result",
    "write_result",
]
