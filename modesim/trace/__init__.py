"""Beam trace: the optical network, cavity eigenmodes, the graph trace and paths
(the Gaussian-beam algebra and ABCD matrices they use are in :mod:`modesim.optics`).

* :mod:`modesim.trace.network` -- nodes and directed edges of a model with their matrices.
* :mod:`modesim.trace.cavity` -- round trips, eigenmodes, g, FSR, finesse, Gouy, mode spacing.
* :mod:`modesim.trace.tracer` -- :func:`trace_beam` -> :class:`BeamTrace` (FINESSE 3's order).
* :mod:`modesim.trace.path` -- the traced beam along a path (rows of ``modesim trace``).
"""

from modesim.trace.tracer import BasisChange, BeamTrace, trace_beam, trace_order

__all__ = ["BasisChange", "BeamTrace", "trace_beam", "trace_order"]
