"""Beam trace: Gaussian-beam algebra, ABCD matrices, cavity eigenmodes, the graph trace
and paths.

* :mod:`modesim.trace.gaussian` -- q from w0/z, w/Rc; w, R, zR, w0, Gouy, overlap, mismatch.
* :mod:`modesim.trace.abcd` -- component matrices (FINESSE 3 conventions) and the ABCD law.
* :mod:`modesim.trace.network` -- nodes and directed edges of a model with their matrices.
* :mod:`modesim.trace.cavity` -- round trips, eigenmodes, g, FSR, finesse, Gouy, mode spacing.
* :mod:`modesim.trace.tracer` -- :func:`trace_beam` -> :class:`BeamTrace` (FINESSE 3's order).
* :mod:`modesim.trace.path` -- the traced beam along a path (rows of ``modesim trace``).
"""

from modesim.trace.tracer import BasisChange, BeamTrace, trace_beam, trace_order

__all__ = ["BasisChange", "BeamTrace", "trace_beam", "trace_order"]
