"""Any text gives either a model or a ModesimError, never another exception
(the CLI must never show a traceback)."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from modesim.api import parse
from modesim.errors import ModesimError

WORDS = [
    "l", "laser", "m", "mirror", "bs", "s", "space", "lens", "alens", "mod", "gauss", "cav",
    "var", "pd", "pd1", "qpd", "bpd", "gouy", "mmd", "cp", "bp", "ad", "dbs", "nothing",
    "link", "modes", "xaxis", "x2axis", "tem", "lambda", "noxaxis", "trace_config",
    "l1", "m1", "m2", "s1", "x", "m1.p1", "m1.p2.o", "l1.p1", "l1.p1.o", "m2.p1.i", "m1.R",
    "x.value", "R=", "T=", "L=", "Rc=", "f=", "w0=", "z=", "maxtem=", "node=", "via=",
    "0", "1", "0.5", "-1", "1m", "10M", "2j", "inf", "pi", "none", "true", "lin", "even",
    "(", ")", "[", "]", ",", "+", "-", "*", "/", "//", "**", "=", " ", " ", " ", "\n", "\n",
    "#c", "'s'", "sqrt(", "abs(", "$", ";",
]  # fmt: skip


@pytest.mark.slow
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.sampled_from(WORDS), max_size=40).map("".join))
def test_random_text_never_raises_anything_but_modesim_error(text):
    try:
        parse(text, "fuzz.kat")
    except ModesimError as exc:
        assert exc.diagnostics
        exc.format()  # formatting must work too


PREFIX = "l l1\nm m1 R=0.9 T=0.1\nm m2 R=0.9 T=0.1\ns s1 l1.p1 m1.p1 L=1\nvar x 2\n"


@pytest.mark.slow
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.sampled_from(WORDS), max_size=14).map("".join))
def test_random_statements_after_a_valid_layout(text):
    try:
        parse(PREFIX + text + "\n", "fuzz.kat")
    except ModesimError as exc:
        for d in exc.diagnostics:
            assert d.pos is None or d.pos.line >= 1
        exc.format()
