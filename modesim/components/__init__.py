"""Optical components, one module per kind: its declaration and its behaviour together.

Each module defines a :class:`~modesim.components.base.ComponentType` subclass and its one
instance ``TYPE``; :data:`COMPONENT_TYPES` lists them in the language reference's order.
To add a component kind, write its module and add it here (CONTRIBUTING.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from modesim.components import (
    alens,
    beamsplitter,
    dbs,
    isolator,
    laser,
    lens,
    mirror,
    modulator,
    nothing,
    space,
)
from modesim.components.base import ComponentType
from modesim.elements.spec import ElementSpec

__all__ = ["COMPONENTS", "COMPONENT_TYPES", "ComponentType", "component_type"]

#: Every component kind, in reference order.
COMPONENT_TYPES: tuple[ComponentType, ...] = (
    laser.TYPE,
    modulator.TYPE,
    space.TYPE,
    mirror.TYPE,
    beamsplitter.TYPE,
    lens.TYPE,
    alens.TYPE,
    nothing.TYPE,
    dbs.TYPE,
    isolator.TYPE,
)

#: The declarations, for the element registry.
COMPONENTS: tuple[ElementSpec, ...] = tuple(t.spec for t in COMPONENT_TYPES)

_BY_NAME: Mapping[str, ComponentType] = MappingProxyType({t.name: t for t in COMPONENT_TYPES})


def component_type(kind: str) -> ComponentType:
    """The type of canonical component kind ``kind`` (KeyError names the known kinds)."""
    try:
        return _BY_NAME[kind]
    except KeyError:
        raise KeyError(f"no component kind {kind!r}; known: {', '.join(_BY_NAME)}") from None
