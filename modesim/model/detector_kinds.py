"""The two rules of the builder that still name detector kinds.

Detectors are becoming units in :mod:`modesim.detectors` (each a ``DetectorType``
declaring its outputs and how it evaluates); until they are, what the builder needs to
know about a detector kind is here and nowhere else in :mod:`modesim.model`, as two
tables keyed by kind: which kinds read a single node, and which have a check of their
parameters together (the gouy detector's choice between spaces and a path). With
``DetectorType``, :func:`detector_node` becomes its ``node(params)`` and
:func:`detector_problems` its ``check(params)``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from modesim.components.base import Problem

__all__ = ["detector_node", "detector_problems"]

#: Detectors whose ``Detector.node`` is their single ``node`` parameter.
_SINGLE_NODE_DETECTORS = frozenset({"pd", "pd1", "pd2", "ad", "fd", "bp", "qpd", "bpd"})


def detector_node(kind: str, params: Mapping[str, Any]) -> str | None:
    """The node a detector of ``kind`` reads (None: it reads a path or a beam pair)."""
    return params.get("node") if kind in _SINGLE_NODE_DETECTORS else None


def detector_problems(kind: str, params: Mapping[str, Any]) -> tuple[Problem, ...]:
    """Problems with a detector's evaluated parameters, shown at its statement."""
    check = _CHECKS.get(kind)
    return check(params) if check is not None else ()


def _gouy_problems(params: Mapping[str, Any]) -> tuple[Problem, ...]:
    """A gouy detector sums the Gouy phases of a list of spaces or along a path."""
    has_path = any(params.get(k) is not None for k in ("from_node", "to_node", "via_node"))
    spaces = params.get("spaces", ())
    if spaces and has_path:
        return (Problem("give either spaces or from_node/to_node, not both"),)
    if not spaces and not has_path:
        return (
            Problem(
                "give a list of spaces or from_node=... to_node=...",
                hint="e.g. gouy g1 from_node=l1.p1.o to_node=m1.p1.i",
            ),
        )
    if has_path and (params.get("from_node") is None or params.get("to_node") is None):
        return (Problem("a path needs both from_node and to_node"),)
    return ()


#: The detectors with a check of their parameters together.
_CHECKS: Mapping[str, Callable[[Mapping[str, Any]], tuple[Problem, ...]]] = {
    "gouy": _gouy_problems,
}
