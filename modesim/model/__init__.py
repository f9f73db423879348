"""The model: immutable component graph (:mod:`~modesim.model.core`), built and
validated from a syntax tree by :mod:`~modesim.model.build`, with parameter
expressions evaluated by :mod:`~modesim.model.expressions`."""
