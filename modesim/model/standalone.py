"""Which statements of a layout stand alone: those whose problems no other line can
change, because their values and checks need no other line. A long layout full of such
problems is refused on its first lines (:func:`modesim.model.build.model_from_text`).

The test reads the element declarations (:attr:`ElementSpec.reads
<modesim.elements.spec.ElementSpec.reads>`: what a kind's checks read beyond its own
arguments) and the syntax tree, and the text of the rest of the file only for the names
its lines declare.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

from modesim.language.syntax import CommandStmt, ElementStmt, Name, Statement, walk
from modesim.model.expressions import CONSTANTS
from modesim.registry import command_spec, element_spec

__all__ = ["Following", "standalone_statements"]

#: The second word of each line: the name an element statement declares (and, on a
#: line inside brackets that does not start a statement, a word that declares nothing,
#: which only makes the test stricter).
_DECLARED = re.compile(r"^[ \t]*[A-Za-z_]\w*[ \t]+([A-Za-z_]\w*)", re.MULTILINE)


@dataclass(frozen=True)
class Following:
    """What the text after some statements can do to them: the names its lines declare
    (``declared``), whether it has a ``link()`` (which names the spaces it makes) and a
    ``lambda()`` (which sets the wavelength). Made once per file: the scans cost about
    0.1 s on 100,000 lines."""

    declared: frozenset[str] = frozenset()
    link: bool = False
    wavelength: bool = False

    @classmethod
    def of(cls, text: str) -> Following:
        return cls(frozenset(_DECLARED.findall(text)), _has(text, "link"), _has(text, "lambda"))

    def __or__(self, other: Following) -> Following:
        return Following(
            self.declared | other.declared,
            self.link or other.link,
            self.wavelength or other.wavelength,
        )


def _has(text: str, word: str) -> bool:
    """Whether ``word`` stands in ``text`` as a word (the substring test first: a word
    boundary search of a long text is several times slower)."""
    return word in text and re.search(rf"\b{word}\b", text) is not None


def standalone_statements(
    statements: Sequence[Statement], rest: str | Following = ""
) -> tuple[Statement, ...]:
    """The statements among ``statements`` whose problems do not depend on any other
    statement of the file (``rest``: the text that follows them, or what it does to
    them, :class:`Following`): commands of no known name (refused whatever their
    arguments), and elements, by what their checks read
    (:attr:`~modesim.elements.spec.ElementSpec.reads`): elements that read nothing else
    (components, detectors, variables, and unknown kinds), spaces (which read the
    ports: a port is taken by the first space joining it) and gauss beams (which read
    the wavelength)

    * whose arguments name only constants, statements that stand alone, and names
      declared nowhere (neither among ``statements`` nor by a line of ``rest``; a name
      with ``__`` may also be a space that a ``link()`` makes): their values and checks
      then come from these statements alone;
    * that declare a name first or after a statement that stands alone (the first
      declaration of a name is the one a duplicate is reported against);
    * for spaces: when no ``link()`` precedes them and the spaces before them that join
      the same components stand alone; for gauss beams: when no ``lambda()`` is in the
      file.

    The largest such set: statements are removed until every one left qualifies."""
    after = rest if isinstance(rest, Following) else Following.of(rest)
    first: dict[str, ElementStmt] = {}
    linked = after.link
    wavelength_set = after.wavelength
    for st in statements:
        if isinstance(st, ElementStmt):
            if element_spec(st.kind) is not None:
                first.setdefault(st.name, st)
        elif st.name == "link":
            linked = True
        elif st.name == "lambda":
            wavelength_set = True
    later = after.declared
    refs: dict[int, frozenset[str]] = {}
    spaces: set[int] = set()
    unknown: set[int] = set()  # commands of no known name: refused whatever the rest
    link_seen = False
    for st in statements:
        if isinstance(st, CommandStmt):
            link_seen = link_seen or st.name == "link"
            if command_spec(st.name) is None:
                unknown.add(id(st))
            continue
        spec = element_spec(st.kind)
        reads = spec.reads if spec is not None else frozenset()
        if (
            "model" in reads
            or ("ports" in reads and link_seen)
            or ("wavelength" in reads and wavelength_set)
        ):
            continue
        refs[id(st)] = _roots(st)
        if "ports" in reads:
            spaces.add(id(st))

    def qualifies(st: Statement, taken: set[str]) -> bool:
        if not isinstance(st, ElementStmt):
            return True  # a command of no known name (the only ones in ``alone``)
        declared = first.get(st.name)
        if declared is not None and declared is not st and element_spec(st.kind) is not None:
            if id(declared) not in alone:
                return False
        if id(st) in spaces and not taken.isdisjoint(refs[id(st)]):
            return False
        for r in refs[id(st)]:
            d = first.get(r)
            if d is not None:
                if id(d) not in alone:
                    return False
            elif r in later or (linked and "__" in r):
                return False
        return True

    alone = set(refs) | unknown
    changed = True
    while changed:
        changed = False
        # The components joined so far by spaces that do not stand alone (in file order,
        # so that one pass settles a chain of spaces on the same component).
        taken: set[str] = set()
        for st in statements:
            key = id(st)
            if key in alone and not qualifies(st, taken):
                alone.discard(key)
                changed = True
            if key in spaces and key not in alone:
                taken |= refs[key]
    return tuple(st for st in statements if id(st) in alone)


def _roots(st: ElementStmt) -> frozenset[str]:
    """The names a statement's arguments refer to, up to the first '.' (the element of
    ``M1.p1.o`` or ``M1.R``), constants aside."""
    return frozenset(
        e.name.partition(".")[0]
        for a in st.args
        for e in walk(a.value)
        if isinstance(e, Name) and e.name not in CONSTANTS
    )
