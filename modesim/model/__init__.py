"""The model: the immutable component graph (:mod:`~modesim.model.core`) and the
builder that makes it from a syntax tree (:func:`modesim.model.build.build_model`).

The builder's passes, in the order they run: :mod:`~modesim.model.binding`
(statements to declarations, arguments to parameters), :mod:`~modesim.model.topology`
(ports, nodes, spaces, links), :mod:`~modesim.model.slots` (a slot per numeric
parameter, as each component type's :mod:`~modesim.model.plans` says),
:mod:`~modesim.model.program` (dependency order, evaluation by
:mod:`~modesim.model.expressions`, overrides), :mod:`~modesim.model.structure` and
:mod:`~modesim.model.commands` (non-numeric parameters, run commands), and
:mod:`~modesim.model.assemble` (checks and the Model), with
:mod:`~modesim.model.values` (coercion and range checks) and
:mod:`~modesim.model.diagnostics` (the problems found) beside them."""
