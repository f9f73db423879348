"""Fuzzing layouts: whatever the text, modesim answers with a model and finite outputs or
a clean error (ModesimError, exit 2 on the command line), never a traceback, never
unbounded memory or time.

Cases come from two generators, both driven by hypothesis with a fixed seed
(derandomized, no example database, so every run tries the same cases):

* **mutated from configs/**: a shipped layout with one to three mutations: a number
  replaced by a hostile one (0, negative, 1e300, 1e-300, inf, 1e999, a 400-digit
  integer, 9**9**9, 1/0, inf-inf), a line deleted, duplicated or moved, hostile text
  inserted (NUL, BOM, control characters, deep nesting, 1,000 chained operators,
  unbalanced brackets, non-ASCII), a keyword argument added to a statement;
* **generated from the grammar**: statements of random registered elements and
  commands, with positional and keyword arguments that are random expressions
  (numbers, names, calls, operators, arrays), on top of a small valid layout.

Each case goes the way of ``modesim check`` (parse, build, :func:`modesim.limits.
preflight`: the first point solved, its outputs finite) and, when that passes and the
analysis has few points, of ``modesim run``. The property: only ModesimError escapes,
each case within :data:`CASE_SECONDS` and :data:`CASE_MEMORY`. A fast subset runs by
default; the slow test runs ``MODESIM_FUZZ_CASES`` cases per generator (default 300,
about a minute; the closing runs used 10,000 each); the counts of a run go to the file
named by ``MODESIM_FUZZ_REPORT`` (if set). A subset of the cases
(``MODESIM_FUZZ_CLI_CASES``, default 3) also goes through the real command line
(``modesim check`` and, if it passes, ``modesim run`` writing the file: exit 0 or 2, no
traceback).
"""

from __future__ import annotations

import json
import os
import resource
import time
import warnings
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

import modesim
from modesim.cli import main
from modesim.errors import ModesimError
from modesim.language.checks import leading_block
from modesim.language.parser import parse_rest, parse_script
from modesim.limits import analysis_points, preflight
from modesim.model.build import build_model, standalone_problems

ROOT = Path(__file__).resolve().parents[2]
#: The shipped layouts mutated; the small ones more often (each costs a first point).
BASES = sorted((ROOT / "configs").glob("*/*.kat"))
SMALL = [p for p in BASES if p.stat().st_size < 2000]
#: Seconds one case may take on a busy machine (parse, build, first point, small run).
CASE_SECONDS = 30.0
#: How much one case may raise the process's peak resident memory (bytes): a small
#: layout that passes the 4 GiB preflight estimate must still not need this much.
CASE_MEMORY = 1024 * 2**20
#: Points up to which an accepted case is also run in full (check already solves the
#: first point).
RUN_POINTS = int(os.environ.get("MODESIM_FUZZ_RUN_POINTS", "5"))
#: Cases per generator in the slow test.
SLOW_CASES = int(os.environ.get("MODESIM_FUZZ_CASES", "300"))

TINY = """\
laser L0 P=1
space s0 L0.p1 ITM.p1 L=0.2
mirror ITM R=0.9 T=0.1 Rc=-2.5
space sarm ITM.p2 ETM.p1 L=1
mirror ETM R=0.99 T=0.01 Rc=2.5
cavity arm ITM.p2.o
pd P_refl ITM.p1.o
"""

HOSTILE_NUMBERS = [
    "0", "-1", "-0", "1e300", "-1e300", "1e-300", "inf", "-inf", "1e999", "1" + "0" * 400,
    "9**9**9", "1/0", "inf-inf", "0*inf", "1e308*10", "nan", "2j", "-1e-320", "1e15", "90.0001",
    "1000000000", "101", "0.5", "1", "3", "360", "1e9", "(-1)**0.5", "sqrt(-1)", "exp(800)",
    "10**308", "1_000", "1m", "5T", "0x10", "1e", ".", "1..2", "[1,2]", "[]", "none", "true",
]  # fmt: skip
HOSTILE_TEXT = [
    "\x00", "\ufeff", "\x1b[31m", "\t", "\r", "\x0c", ";", "(", ")", "[", "]", "=", "==", "'",
    '"', "#", "&", "\\", "é", "\u202e", "x" * 5000, "+".join(["1"] * 1000), "-" * 1000 + "1",
    "abs(" * 500 + "1" + ")" * 500, "(" * 1000 + "1" + ")" * 1000, "[" * 200 + "]" * 200,
    "\n" * 50, "xaxis(ITM.phi, lin, 0, 1, 1000000000)", "modes(maxtem=100000)",
    "modes([[0,0],[200,0]])", "noxaxis()", "lambda(0)", "var x x", "var y 1e999",
]  # fmt: skip
EXTRA_KEYWORDS = [
    "R", "T", "L", "phi", "Rc", "xbeta", "ybeta", "alpha", "f", "P", "w0", "z", "n", "m",
    "order", "midx", "outer", "r", "nr", "priority", "maxtem", "phase", "radius", "gap",
]  # fmt: skip

COUNTS: Counter[str] = Counter()


# ------------------------------------------------------------------- the property
def check_case(text: str, run: bool = True) -> str:
    """Parse, build and check ``text`` as ``modesim check`` does and, if it is accepted
    and small, run it: 'refused' (a ModesimError), 'checked' or 'ran'. Anything but a
    ModesimError propagates (the failure)."""
    start = time.monotonic()
    peak = _peak_rss()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            model = modesim.parse(text, "fuzz.kat")
            preflight(model)
            outcome = "checked"
            if run and analysis_points(model) <= RUN_POINTS:
                result = model.run()
                _require_finite(result)
                outcome = "ran"
        except ModesimError as exc:
            assert exc.diagnostics, "a ModesimError without a diagnostic"
            exc.format()  # formatting the message must not fail either
            outcome = "refused"
    check_standalone_problems(text, None if outcome == "refused" else ())
    check_two_part_parse(text)
    elapsed = time.monotonic() - start
    assert elapsed < CASE_SECONDS, f"one case took {elapsed:.1f} s"
    grown = _peak_rss() - peak
    assert grown < CASE_MEMORY, f"one case raised the peak memory by {grown / 2**20:.0f} MiB"
    COUNTS[outcome] += 1
    if sum(COUNTS.values()) % 200 == 0:
        _write_report()  # a long run's counts so far
    return outcome


def check_standalone_problems(text: str, problems: tuple | None) -> None:
    """The second property: every problem of the statements that stand alone
    (:func:`modesim.model.build.standalone_problems`, what a long file is refused on
    early) is a problem of the whole file (``problems``: the whole file's, () when it
    was accepted, None to build it here)."""
    try:
        script = parse_script(text, "fuzz.kat")
    except ModesimError:
        return
    alone = list(standalone_problems(script))
    # And those of the first half, the second half being text not yet parsed.
    block = leading_block(script.source, script.source.count("\n") // 2)
    if block is not None:
        try:
            head = parse_script(block[0], "fuzz.kat")
        except ModesimError:
            pass
        else:
            alone += standalone_problems(head, script.source[len(block[0]) :])
    if not alone:
        return
    if problems is None:
        try:
            build_model(script)
            problems = ()
        except ModesimError as exc:
            problems = exc.diagnostics
    whole = {(d.message, d.pos) for d in problems}
    extra = [d.format() for d in alone if (d.message, d.pos) not in whole]
    assert not extra, "problems of standalone statements the whole file does not have:\n" + (
        "\n".join(extra)
    )
    COUNTS["standalone problems checked"] += 1


def check_two_part_parse(text: str) -> None:
    """The third property: parsed in two parts, as a long file is (its first half, then
    :func:`modesim.language.parser.parse_rest`), ``text`` gives the syntax tree, or the
    errors, that parsing it whole gives."""
    source = text[1:] if text.startswith("\ufeff") else text
    block = leading_block(source, source.count("\n") // 2)
    if block is None:
        return
    try:
        head = parse_script(block[0], "fuzz.kat")
    except ModesimError:
        return  # model_from_text parses such a file whole
    try:
        whole = parse_script(source, "fuzz.kat")
    except ModesimError as exc:
        with pytest.raises(ModesimError) as info:
            parse_rest(head, source)
        assert info.value.diagnostics == exc.diagnostics
    else:
        assert parse_rest(head, source) == whole
    COUNTS["two-part parses compared"] += 1


def _peak_rss() -> int:
    """The process's peak resident memory so far (bytes; Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _require_finite(result) -> None:
    for name in result.outputs:
        value = np.asarray(result[name])
        if value.dtype.kind in "fc":
            flagged = result.flags.get("untraced") if hasattr(result, "flags") else None
            bad = ~np.isfinite(value)
            if flagged is not None:
                bad &= ~np.asarray(flagged).reshape(
                    bad.shape[: np.ndim(flagged)] + (1,) * (bad.ndim - np.ndim(flagged))
                )
            assert not bad.any(), f"output {name} is not finite and not flagged"


def cli_case(tmp_path: Path, text: str) -> None:
    """``modesim check`` (and ``run`` if check accepts): exit 0 or 2, no traceback."""
    path = tmp_path / "fuzz.kat"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    runner = CliRunner()
    r = runner.invoke(main, ["check", str(path)])
    assert r.exit_code in (0, 2), r.output
    assert "Traceback" not in r.output and "internal error" not in r.output
    COUNTS[f"cli check exit {r.exit_code}"] += 1
    if r.exit_code == 0:
        r = runner.invoke(main, ["run", str(path), "-o", str(tmp_path / "f.h5"), "--force", "-q"])
        assert r.exit_code in (0, 2), r.output
        assert "Traceback" not in r.output and "internal error" not in r.output
        COUNTS[f"cli run exit {r.exit_code}"] += 1


# ------------------------------------------------------------------- generators
def _numbers_spans(text: str) -> list[tuple[int, int]]:
    import re

    return [m.span() for m in re.finditer(r"(?<![A-Za-z_.])\d[\d.eE+-]*[pnumkMGT]?", text)]


@st.composite
def mutated_layouts(draw) -> str:
    base = draw(st.sampled_from(SMALL * 3 + BASES))
    text = base.read_text(encoding="utf-8")
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(
            st.sampled_from(["number", "number", "delete", "dup", "move", "insert", "keyword"])
        )
        lines = text.splitlines(keepends=True)
        if kind == "number":
            spans = _numbers_spans(text)
            if spans:
                a, b = draw(st.sampled_from(spans))
                text = text[:a] + draw(st.sampled_from(HOSTILE_NUMBERS)) + text[b:]
        elif kind in ("delete", "dup", "move") and lines:
            i = draw(st.integers(0, len(lines) - 1))
            line = lines.pop(i)
            if kind == "dup":
                lines[i:i] = [line, line]
            elif kind == "move":
                lines.insert(draw(st.integers(0, len(lines))), line)
            text = "".join(lines)
        elif kind == "insert":
            i = draw(st.integers(0, len(text)))
            text = text[:i] + draw(st.sampled_from(HOSTILE_TEXT)) + text[i:]
        elif kind == "keyword" and lines:
            i = draw(st.integers(0, len(lines) - 1))
            if lines[i].strip() and not lines[i].lstrip().startswith("#") and "(" not in lines[i]:
                kw = draw(st.sampled_from(EXTRA_KEYWORDS))
                value = draw(st.sampled_from(HOSTILE_NUMBERS))
                lines[i] = lines[i].rstrip("\n") + f" {kw}={value}\n"
                text = "".join(lines)
    return text


NAMES = ["L0", "ITM", "ETM", "arm", "sarm", "s0", "ITM.p1", "ETM.p2.o", "ITM.p2.o", "ITM.Rc",
         "ETM.phi", "x", "pi", "inf", "lin", "log", "none", "foo", "L0.p1", "P_refl"]  # fmt: skip
FUNCS = ["abs", "sqrt", "exp", "log", "sin", "cos", "arctan2", "deg2rad", "real", "nosuch"]


def expressions(max_leaves: int = 6):
    leaf = st.one_of(
        st.sampled_from(HOSTILE_NUMBERS[:25]),
        st.sampled_from(NAMES),
        st.floats(allow_nan=False, allow_infinity=False).map(repr),
        st.integers(-(10**6), 10**6).map(str),
    )

    def extend(inner):
        return st.one_of(
            st.tuples(inner, st.sampled_from(["+", "-", "*", "/", "//", "**"]), inner).map(
                lambda t: f"({t[0]}{t[1]}{t[2]})"
            ),
            inner.map(lambda e: f"-{e}"),
            st.tuples(st.sampled_from(FUNCS), st.lists(inner, min_size=0, max_size=2)).map(
                lambda t: f"{t[0]}({','.join(t[1])})"
            ),
            st.lists(inner, max_size=3).map(lambda xs: "[" + ",".join(xs) + "]"),
        )

    return st.recursive(leaf, extend, max_leaves=max_leaves)


#: Built once: a recursive strategy is costly to make, and every argument draws one.
EXPRESSIONS = expressions()


@st.composite
def grammar_layouts(draw) -> str:
    from modesim.registry import COMMAND_TABLE, ELEMENTS

    kinds = sorted(ELEMENTS)
    commands = sorted(COMMAND_TABLE)
    out = [TINY]
    for i in range(draw(st.integers(1, 4))):
        if draw(st.booleans()):
            kind = draw(st.sampled_from(kinds))
            spec = ELEMENTS[kind]
            args = []
            for p in spec.params[: draw(st.integers(0, len(spec.params)))]:
                value = draw(st.one_of(EXPRESSIONS, st.sampled_from(NAMES)))
                if draw(st.booleans()):
                    args.append(f"{p.name}={value}")
                elif not args or "=" not in args[-1]:
                    args.append(value)
            name = draw(st.sampled_from([f"e{i}", "ITM", "L0", "x", "9bad"]))
            out.append(
                f"{kind} {name} {' '.join(a.replace(' ', '') for a in args)}".rstrip() + "\n"
            )
        else:
            name = draw(st.sampled_from(commands))
            spec = COMMAND_TABLE[name]
            args = [
                draw(EXPRESSIONS) for _ in spec.params[: draw(st.integers(0, len(spec.params)))]
            ]
            out.append(f"{name}({', '.join(args)})\n")
    return "".join(out)


# ------------------------------------------------------------------- tests
FAST = settings(
    max_examples=20,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
SLOW = settings(FAST, max_examples=SLOW_CASES)


@seed(12)
@FAST
@given(mutated_layouts())
def test_mutated_shipped_layouts_are_refused_cleanly_or_run(text):
    check_case(text)


@seed(12)
@FAST
@given(grammar_layouts())
def test_layouts_from_the_grammar_are_refused_cleanly_or_run(text):
    check_case(text)


@seed(13)
@settings(FAST, max_examples=int(os.environ.get("MODESIM_FUZZ_CLI_CASES", "3")))
@given(st.one_of(mutated_layouts(), grammar_layouts()))
def test_the_command_line_answers_fuzzed_layouts_with_exit_0_or_2(tmp_path_factory, text):
    cli_case(tmp_path_factory.mktemp("fuzz"), text)


@pytest.mark.slow
@seed(1212)
@SLOW
@given(mutated_layouts())
def test_many_mutated_shipped_layouts(text):
    check_case(text)


@pytest.mark.slow
@seed(1213)
@SLOW
@given(grammar_layouts())
def test_many_layouts_from_the_grammar(text):
    check_case(text)


def _write_report() -> None:
    report = os.environ.get("MODESIM_FUZZ_REPORT")
    if report:
        Path(report).write_text(json.dumps(dict(COUNTS), indent=1) + "\n")


def teardown_module() -> None:
    _write_report()


def test_the_property_itself_tells_refused_from_accepted():
    # The harness must be able to fail: a good layout is accepted, a bad one refused.
    assert check_case(TINY) in ("checked", "ran")
    assert check_case(TINY + "mirror M R=2\n") == "refused"
