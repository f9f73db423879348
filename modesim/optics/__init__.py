"""Pure optics kernels shared by every stage: functions of numbers and arrays only.

* :mod:`modesim.optics.gaussian` -- q from w0/z, w/Rc; w, R, zR, w0, Gouy, overlap, mismatch.
* :mod:`modesim.optics.abcd` -- ray-transfer matrices (FINESSE 3 conventions), the ABCD law.
* :mod:`modesim.optics.hermite` -- Hermite functions and Gouy-phase-free HG mode functions.

Nothing here knows a model, a component or a node: the components, the trace, the modal
solver and the detectors all build on these.
"""
