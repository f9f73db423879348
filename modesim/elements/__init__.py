"""Element and command declarations (one per element) and their registry.

See :mod:`modesim.elements.spec` for the declaration types and
``python -m modesim.elements.reference`` for the generated language reference.
"""

from modesim.elements.registry import (
    COMMAND_SPECS,
    COMMAND_TABLE,
    ELEMENT_SPECS,
    ELEMENTS,
    command_spec,
    element_spec,
)
from modesim.elements.spec import REQUIRED, ElementSpec, ParamSpec

__all__ = [
    "COMMAND_SPECS",
    "COMMAND_TABLE",
    "ELEMENTS",
    "ELEMENT_SPECS",
    "REQUIRED",
    "ElementSpec",
    "ParamSpec",
    "command_spec",
    "element_spec",
]
