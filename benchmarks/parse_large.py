"""Time parse + build of a generated 5,000-line layout (target: well under 1 s).

    python benchmarks/parse_large.py [--lines N] [--repeat K]

The layout is a long chain: a laser, then groups of a mirror, a lens, a space
with an expression referencing a var and the previous mirror, detectors and a
link; it exercises the lexer, the LALR parser, reference resolution, dependency
ordering and model assembly. Prints the best of K runs for each stage.
"""

from __future__ import annotations

import argparse
import time


def make_layout(n_lines: int) -> str:
    """A valid layout of about ``n_lines`` lines."""
    out = ["# generated benchmark layout", "var L0 0.5", "l laser P=1.5 f=0", "lambda(1064n)"]
    i = 0
    prev = ("laser", "p1")
    while len(out) < n_lines - 2:
        m, f = f"m{i}", f"lens{i}"
        out.append(f"m {m} R=0.9-{i % 7}*1m T=1-{m}.R-10u Rc=[{2 + i % 5}.5, 3.25] phi={i % 90}")
        out.append(f"s s{i}a {prev[0]}.{prev[1]} {m}.p1 L=L0*(1+{i % 3}) nr=1")
        out.append(f"lens {f} f=abs(-{1 + i % 4}.2)")
        out.append(f"link({m}, L0/2, {f})")
        out.append(f"pd1 P{i} {m}.p1.o f=10M phase={i % 360} # detector")
        prev = (f, "p2")
        i += 1
    out.append("gauss g0 laser.p1.o w0=1m z=-0.5")
    out.append("modes(maxtem=2)")
    return "\n".join(out[:n_lines]) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lines", type=int, default=5000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--baseline-lines", type=int, default=300)
    args = ap.parse_args()

    from modesim.language.parser import _lark, parse_script
    from modesim.model.build import build_model, model_from_text

    text = make_layout(args.lines)
    t0 = time.process_time()
    _lark()
    t_grammar = time.process_time() - t0

    # CPU time of this process (time.process_time): on a loaded machine wall-clock
    # time mostly measures the other processes.
    best_parse = best_build = float("inf")
    for _ in range(args.repeat):
        t0 = time.process_time()
        script = parse_script(text, "bench.kat")
        t1 = time.process_time()
        model = build_model(script, text, "bench.kat")
        t2 = time.process_time()
        best_parse = min(best_parse, t1 - t0)
        best_build = min(best_build, t2 - t1)
    # The way files are read (modesim.load, the CLI): a layout longer than 1,000 lines
    # in two parts, its first block checked for problems that stand alone.
    best_text = float("inf")
    for _ in range(args.repeat):
        t0 = time.process_time()
        model_from_text(text, "bench.kat")
        best_text = min(best_text, time.process_time() - t0)
    t0 = time.process_time()
    model.with_overrides({"L0": 0.6})
    t_override = time.process_time() - t0

    print(
        f"lines: {text.count(chr(10))}, statements: {len(script.statements)}, "
        f"components: {len(model.components)}, detectors: {len(model.detectors)}"
    )
    print(f"grammar load (once per process): {t_grammar * 1e3:8.1f} ms")
    print(f"CPU times, best of {args.repeat}:")
    print(f"  parse:                          {best_parse * 1e3:8.1f} ms")
    print(f"  build:                          {best_build * 1e3:8.1f} ms")
    print(f"  parse + build:                  {(best_parse + best_build) * 1e3:8.1f} ms")
    print(f"  model_from_text (two parts):    {best_text * 1e3:8.1f} ms")
    print(f"  one override (L0, all spaces):  {t_override * 1e3:8.1f} ms")

    # Baseline: FINESSE 3 parsing and building the same kind of layout, when importable.
    # Its parser is far slower (about 470 s for the 5,000 lines here, 2026-12-12), so
    # both are timed on a smaller layout of --baseline-lines lines.
    try:
        import finesse
    except ImportError:
        print("baseline: finesse not importable")
        return
    import warnings

    small = make_layout(args.baseline_lines)
    t0 = time.process_time()
    build_model(parse_script(small, "small.kat"), small, "small.kat")
    t_ms = time.process_time() - t0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = time.process_time()
        finesse.Model().parse(small)
        t_finesse = time.process_time() - t0
    print(
        f"baseline, {args.baseline_lines} lines: modesim {t_ms * 1e3:.1f} ms, "
        f"FINESSE 3 {t_finesse * 1e3:.1f} ms, ratio {t_finesse / t_ms:.1f}"
    )


if __name__ == "__main__":
    main()
