"""User-facing errors with source positions.

Every problem a user can cause (bad syntax, unknown element, unstable cavity, ...)
is reported as a :class:`Diagnostic` carrying the position of the offending token,
collected into one :class:`ModesimError`. The CLI formats them as
``FILE:LINE:COL: message``, the source line, a caret under the token and a
suggestion, and exits with status 2. Nothing else in the package raises for user
input.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class SourcePos:
    """A span in a layout file; lines and columns are 1-based, end exclusive."""

    file: str
    line: int
    column: int
    end_line: int | None = None
    end_column: int | None = None

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"


@dataclass(frozen=True)
class Diagnostic:
    """One problem found in user input."""

    message: str
    pos: SourcePos | None = None
    suggestion: str | None = None

    def format(self, source: str | None = None) -> str:
        """Render as ``FILE:LINE:COL: message`` + source line + caret + hint."""
        head = f"{self.pos}: {self.message}" if self.pos else self.message
        lines = [head]
        if self.pos is not None and source is not None:
            src_lines = source.splitlines()
            if 1 <= self.pos.line <= len(src_lines):
                text = src_lines[self.pos.line - 1]
                lines.append(f"    {text}")
                width = 1
                if self.pos.end_line == self.pos.line and self.pos.end_column:
                    width = max(1, self.pos.end_column - self.pos.column)
                lines.append("    " + " " * (self.pos.column - 1) + "^" * width)
        if self.suggestion:
            lines.append(f"  hint: {self.suggestion}")
        return "\n".join(lines)


class ModesimError(Exception):
    """The single exception type for problems in user input.

    Carries one or more diagnostics so that a layout with several mistakes is
    reported in one go.
    """

    def __init__(self, diagnostics: Diagnostic | Iterable[Diagnostic], source: str | None = None):
        if isinstance(diagnostics, Diagnostic):
            diagnostics = [diagnostics]
        self.diagnostics: tuple[Diagnostic, ...] = tuple(diagnostics)
        self.source = source
        super().__init__("\n".join(d.format() for d in self.diagnostics))

    @classmethod
    def at(
        cls, message: str, pos: SourcePos | None = None, suggestion: str | None = None
    ) -> ModesimError:
        return cls(Diagnostic(message, pos, suggestion))

    def format(self, source: str | None = None) -> str:
        src = source if source is not None else self.source
        return "\n".join(d.format(src) for d in self.diagnostics)


def did_you_mean(word: str, candidates: Sequence[str]) -> str | None:
    """Suggest the closest candidate to a misspelt ``word`` (or None)."""
    import difflib

    close = difflib.get_close_matches(word, list(candidates), n=1, cutoff=0.6)
    if not close:
        close = difflib.get_close_matches(word.lower(), [c.lower() for c in candidates], n=1)
        if close:
            lowered = {c.lower(): c for c in candidates}
            close = [lowered[close[0]]]
    return f"did you mean '{close[0]}'?" if close else None
