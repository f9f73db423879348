"""Golden layouts (tests/golden/*.kat): each bad layout's full error report
(every diagnostic with FILE:LINE:COL, source line, caret and hint) equals its
.err file; each good layout builds.

To update after an intended change of wording, regenerate the .err files with
``python tests/model/test_golden_layouts.py`` and review the diff.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from modesim.api import load, parse
from modesim.errors import ModesimError

GOLDEN = Path(__file__).resolve().parents[1] / "golden"
BAD = sorted(p for p in GOLDEN.glob("*.kat") if p.with_suffix(".err").exists())
GOOD = sorted(p for p in GOLDEN.glob("*.kat") if not p.with_suffix(".err").exists())


def report(path: Path) -> str:
    """The error report of a layout ('' if it builds), with its file name."""
    try:
        parse(path.read_text(), path.name)
    except ModesimError as exc:
        return exc.format() + "\n"
    return ""


def test_there_are_golden_layouts():
    assert len(BAD) >= 4 and len(GOOD) >= 1


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_error_report_matches_golden(path):
    assert report(path) == path.with_suffix(".err").read_text()


@pytest.mark.parametrize("path", GOOD, ids=[p.stem for p in GOOD])
def test_good_layout_builds(path):
    model = load(path)
    assert model.components and model.source_file == str(path)


if __name__ == "__main__":  # regenerate the .err files
    for p in BAD or sorted(GOLDEN.glob("*_errors.kat")):
        p.with_suffix(".err").write_text(report(p))
        sys.stdout.write(f"wrote {p.with_suffix('.err')}\n")
