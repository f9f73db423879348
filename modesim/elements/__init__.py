"""Declarations of elements and commands: the types, the trace sources, the variables and
the commands.

:mod:`modesim.elements.spec` holds the declaration types; the components
(:mod:`modesim.components`) and detectors (:mod:`modesim.detectors`) declare themselves
beside their behaviour, the trace sources, variables and commands here
(:mod:`~modesim.elements.sources`, :mod:`~modesim.elements.commands`);
:mod:`modesim.registry` looks them all up by name.
``python -m modesim.reference`` prints the generated language reference.
"""
