"""The problems the builder's passes find, collected in the order found and reported
together, sorted by position."""

from __future__ import annotations

from collections.abc import Callable, Iterable

from modesim.errors import Diagnostic, SourcePos, did_you_mean

__all__ = ["SUGGESTION_LIMIT", "Report", "sorted_diagnostics"]

#: A build searches "did you mean" suggestions for its first this many problems only:
#: each search lists and compares the declared names, so a file with an unknown name
#: on each of its 100,000 lines would otherwise take hours (quadratic in its size).
SUGGESTION_LIMIT = 100


class Report:
    """An append-only list of diagnostics shared by the passes of one build.

    The only mutable object the passes share: every pass returns its results and adds
    the problems it finds here, so that one :class:`~modesim.errors.ModesimError`
    carries all of them."""

    __slots__ = ("items",)

    def __init__(self) -> None:
        self.items: list[Diagnostic] = []

    def error(self, message: str, pos: SourcePos | None, hint: str | None = None) -> None:
        self.items.append(Diagnostic(message, pos, hint))

    def add(self, diagnostic: Diagnostic) -> None:
        self.items.append(diagnostic)

    def suggest(self, word: str, candidates: Callable[[], Iterable[str]]) -> str | None:
        """:func:`~modesim.errors.did_you_mean` among ``candidates()`` while fewer than
        :data:`SUGGESTION_LIMIT` problems were found, None after (``candidates`` is
        only called then: listing a large layout's names costs as much as the search)."""
        if len(self.items) >= SUGGESTION_LIMIT:
            return None
        return did_you_mean(word, list(candidates()))

    def __bool__(self) -> bool:
        return bool(self.items)


def sorted_diagnostics(diags: Iterable[Diagnostic]) -> list[Diagnostic]:
    """By position (those without one last; ties keep the order found), each
    (message, position) once."""

    def key(d: Diagnostic) -> tuple[int, int, int]:
        p = d.pos
        return (0, p.line, p.column) if p is not None else (1, 0, 0)

    seen = set()
    out = []
    for d in sorted(diags, key=key):
        k = (d.message, d.pos)
        if k not in seen:
            seen.add(k)
            out.append(d)
    return out
