"""A scoped pause of the cyclic garbage collector for allocation-heavy passes."""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def gc_paused() -> Iterator[None]:
    """Pause the cyclic GC for the duration of the block.

    Parsing and building allocate hundreds of thousands of small, acyclic objects
    (tokens, syntax nodes, positions); the collector's repeated full scans of
    them cost about 40 % of the run time of a 5,000-line layout. Reference
    counting still frees everything; the collector is re-enabled (if it was on)
    on exit, also on error.
    """
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()
