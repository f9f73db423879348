"""A corpus of broken layouts (syntax_error_corpus.jsonl, one JSON object a line:
the text and its diagnostics as [message, line, column, end_line, end_column,
hint]) pins every syntax-error message, with its position and hint.

Which tokens a message lists as expected follows from the LALR automaton, so a
change of the grammar's rules (even one that keeps the language) can change the
messages; this corpus catches that. The texts are mutations (a character
deleted or inserted, a piece cut out) of the layouts in configs/ and
tests/golden/, at most a few per distinct message, plus some layouts with several
errors; their diagnostics were recorded with the parser that drove lark's tables
directly, before the parser moved to lark's public API. Messages that depend on
the element registry (an unknown word, a kind without a name) are left to
test_syntax_errors.py.

After an intended change of wording, regenerate the diagnostics with
``python tests/language/test_syntax_error_corpus.py`` and review the diff.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from modesim.errors import ModesimError
from modesim.language.parser import parse_script

CORPUS = Path(__file__).with_name("syntax_error_corpus.jsonl")
CASES = [json.loads(line) for line in CORPUS.read_text(encoding="utf-8").splitlines()]


def rows(exc: ModesimError) -> list[list]:
    """[message, line, column, end_line, end_column, hint] of each diagnostic."""
    return [
        [d.message, d.pos.line, d.pos.column, d.pos.end_line, d.pos.end_column, d.suggestion]
        for d in exc.diagnostics
        if d.pos is not None
    ]


def diagnostics(text: str) -> list[list]:
    with pytest.raises(ModesimError) as info:
        parse_script(text, "bad.kat")
    assert all(d.pos is not None for d in info.value.diagnostics)
    return rows(info.value)


def test_the_corpus_covers_many_messages():
    messages = {d[0] for case in CASES for d in case["diagnostics"]}
    assert len(CASES) >= 300 and len(messages) >= 100


@pytest.mark.parametrize("case", CASES, ids=[str(i) for i in range(len(CASES))])
def test_diagnostics_are_unchanged(case):
    assert diagnostics(case["text"]) == case["diagnostics"]


if __name__ == "__main__":  # record the current diagnostics of the same texts
    lines = []
    for case in CASES:
        try:
            parse_script(case["text"], "bad.kat")
        except ModesimError as exc:
            record = {"text": case["text"], "diagnostics": rows(exc)}
        else:
            sys.exit(f"no longer an error: {case['text']!r}")
        lines.append(json.dumps(record, ensure_ascii=False))
    CORPUS.write_text("\n".join(lines) + "\n", encoding="utf-8")
    sys.stdout.write(f"wrote {CORPUS} ({len(lines)} cases)\n")
