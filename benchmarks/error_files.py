"""Time ``modesim check`` on 100,000-line layouts with an error on every line (target:
under 2 s each, process start included), and FINESSE 3 refusing the same kind of
file (1,000 lines) beside modesim on that file.

    python benchmarks/error_files.py [--lines N] [--repeat K] [--finesse-lines M]

One file per kind of error: a value out of range, a syntax error, an unknown element,
a duplicate name, an unknown parameter, a reference to a name declared nowhere, a
space joining a component declared nowhere (every space also takes a port already
taken), a detector at a node of a component declared nowhere, gauss beams with a
negative waist, and an unknown command.
Wall-clock times of a fresh ``modesim check`` process, the median of K runs, with one
BLAS thread.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

KINDS = {
    "value out of range": "m M{i} R=2 T=0",
    "syntax error": "m M{i} R=0.5 T=0.5 ;",
    "unknown element": "foo F{i} 1",
    "duplicate name": "m M1 R=0.5 T=0.5",
    "unknown parameter": "m M{i} X=0.5",
    "name declared nowhere": "m M{i} R=x T=0",
    "space to no component": "s S{i} M.p1 N{i}.p1",
    "node of no component": "pd P{i} Q{i}.p1.o",
    "gauss beam, w0 < 0": "gauss g{i} L0.p1.o w0=-1 z=0",
    "unknown command": "foo({i})",
}

ENV = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def layout(kind: str, lines: int) -> str:
    """``lines`` lines of the statement of ``kind``, numbered."""
    line = KINDS[kind]
    return "".join(line.format(i=i) + "\n" for i in range(lines))


def time_check(path: Path, repeat: int) -> tuple[float, int]:
    """Median wall-clock seconds of ``modesim check PATH`` and its exit status."""
    times = []
    code = 0
    for _ in range(repeat):
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-c", "from modesim.cli import main; main()", "check", str(path)],
            capture_output=True,
            env=ENV,
            check=False,
        )
        times.append(time.perf_counter() - t0)
        code = proc.returncode
    return statistics.median(times), code


def time_in_process(text: str, repeat: int, finesse: bool) -> float | None:
    """Median seconds to refuse ``text``: modesim's parse and build, or FINESSE 3's
    ``finesse.script.parse`` (None if FINESSE is not importable)."""
    if finesse:
        try:
            import finesse.script
        except ImportError:
            return None
        run = finesse.script.parse
    else:
        from modesim.model.build import model_from_text

        def run(t: str) -> object:
            return model_from_text(t, "bench.kat")

    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        try:
            run(text)
        except Exception:
            pass
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lines", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--finesse-lines", type=int, default=1000)
    args = ap.parse_args()

    print(f"modesim check on {args.lines:,}-line files, median of {args.repeat} runs:")
    with tempfile.TemporaryDirectory() as tmp:
        for kind in KINDS:
            path = Path(tmp) / "errors.kat"
            path.write_text(layout(kind, args.lines), encoding="utf-8")
            seconds, code = time_check(path, args.repeat)
            print(f"  {kind:24s} {seconds:7.2f} s   exit {code}")

    n = args.finesse_lines
    print(f"\nrefusing a {n:,}-line file in one process, median of {args.repeat} runs:")
    print(f"  {'':24s} {'modesim':>9s} {'FINESSE 3':>10s} {'ratio':>7s}")
    for kind in KINDS:
        text = layout(kind, n)
        ours = time_in_process(text, args.repeat, finesse=False)
        theirs = time_in_process(text, args.repeat, finesse=True)
        assert ours is not None
        if theirs is None:
            print(f"  {kind:24s} {ours * 1e3:7.1f} ms  (FINESSE 3 not importable)")
        else:
            print(f"  {kind:24s} {ours * 1e3:7.1f} ms {theirs * 1e3:8.1f} ms {theirs / ours:7.1f}")


if __name__ == "__main__":
    main()
