"""Detectors, one module per family, each holding its detectors' declarations and
behaviour: :mod:`~modesim.detectors.power` (pd, pd1, pd2), :mod:`~modesim.detectors.amplitude`
(ad, fd), :mod:`~modesim.detectors.beam_properties` (bp, gouy, mmd, cp),
:mod:`~modesim.detectors.segmented` (qpd, bpd, and the segment geometry of split pds).
:mod:`~modesim.detectors.base` is the interface, :mod:`~modesim.detectors.registry` lists
the types, :mod:`~modesim.detectors.outputs` drives them for a model.
"""
