"""Per-point cost of a sweep, modesim against FINESSE 3 in the same run.

Four workloads (layouts in benchmarks/layouts/, each with its own xaxis whose number of
steps is set here): a plane-wave Fabry-Perot with PDH (ETM.phi), a power-recycled
Michelson with two arm cavities at maxtem 4 (EX.phi), a misaligned cavity at maxtem 10
(ETM.phi) and a mismatched cavity whose input beam is moved (s1.L) at maxtem 20.

Each program runs each layout, from its text to the outputs, at a short and a long
xaxis; the per-point cost is the slope between the two and the start-up cost the
intercept. Runs alternate between the programs; the medians of ``--repeats`` are shown.
BLAS uses one thread.

    python benchmarks/per_point.py [--repeats 3] [--only NAME ...]
    python benchmarks/per_point.py --rss       # peak RSS of a 1,000-point sweep
    python benchmarks/per_point.py --profile plane_wave_fp_pdh   # where the time goes
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

LAYOUTS = Path(__file__).parent / "layouts"

#: name -> (short, long) number of xaxis steps
WORKLOADS = {
    "plane_wave_fp_pdh": (200, 20000),
    "prfpmi_maxtem4": (20, 200),
    "misaligned_cavity_maxtem10": (20, 200),
    "mismatched_cavity_maxtem20": (4, 20),
}


def layout(name: str, steps: int) -> str:
    return (LAYOUTS / f"{name}.kat").read_text().replace("POINTS", str(steps))


def run_modesim(text: str) -> float:
    from modesim.api import parse

    t0 = time.perf_counter()
    parse(text).run()
    return time.perf_counter() - t0


def run_finesse(text: str) -> float:
    import finesse

    t0 = time.perf_counter()
    model = finesse.Model()
    model.parse(text)
    model.run()
    return time.perf_counter() - t0


def measure(name: str, repeats: int, with_finesse: bool) -> dict[str, tuple[float, float]]:
    """{program: (seconds per point, start-up seconds)} as medians over ``repeats``."""
    short, long = WORKLOADS[name]
    programs = {"modesim": run_modesim}
    if with_finesse:
        programs["finesse"] = run_finesse
    samples: dict[str, list[tuple[float, float]]] = {p: [] for p in programs}
    for _ in range(repeats):
        for prog, fn in programs.items():
            t_short = fn(layout(name, short))
            t_long = fn(layout(name, long))
            slope = (t_long - t_short) / (long - short)
            samples[prog].append((slope, t_short - slope * (short + 1)))
    return {
        p: (statistics.median(s for s, _ in v), statistics.median(i for _, i in v))
        for p, v in samples.items()
    }


def _peak_rss(text: str) -> tuple[float, float]:
    """(peak RSS in MB, seconds) of running ``text`` in a fresh process."""
    code = (
        "import resource, sys\n"
        "from modesim.api import parse\n"
        "parse(sys.stdin.read()).run()\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)\n"
    )
    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", code], input=text, capture_output=True, text=True, check=True
    )
    return float(out.stdout), time.perf_counter() - t0


def rss() -> None:
    """Peak RSS of misaligned-cavity sweeps at maxtem 20, each in a fresh process: 1,000
    points of a tuning (solved as arrays) and 300 of a tilt (point by point, every
    point a new sparse LU: the caches' byte budgets bound the memory)."""
    base = layout("misaligned_cavity_maxtem10", 999).replace("maxtem=10", "maxtem=20")
    mb, dt = _peak_rss(base)
    print(f"misaligned cavity, maxtem 20, ETM.phi, 1000 points: peak RSS {mb:.0f} MB ({dt:.1f} s)")
    tilt = base.replace("xaxis(ETM.phi, lin, -0.5, 0.5, 999)", "xaxis(ETM.xbeta, lin, 0, 2u, 299)")
    mb, dt = _peak_rss(tilt)
    print(f"misaligned cavity, maxtem 20, ETM.xbeta, 300 points: peak RSS {mb:.0f} MB ({dt:.1f} s)")


def profile(name: str) -> None:
    import cProfile
    import pstats

    text = layout(name, WORKLOADS[name][1])
    from modesim.api import parse

    model = parse(text)
    prof = cProfile.Profile()
    prof.enable()
    model.run()
    prof.disable()
    pstats.Stats(prof).sort_stats("tottime").print_stats(15)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", nargs="+", choices=sorted(WORKLOADS))
    ap.add_argument("--rss", action="store_true")
    ap.add_argument("--profile", choices=sorted(WORKLOADS))
    args = ap.parse_args()
    if args.rss:
        rss()
        return
    if args.profile:
        profile(args.profile)
        return
    try:
        import finesse  # noqa: F401

        with_finesse = True
    except ImportError:
        with_finesse = False
        print("finesse not importable: timing modesim only")
    head = ("workload", "modesim ms/pt", "FINESSE ms/pt", "ratio", "modesim start s", "FIN start s")
    print(f"{head[0]:<28}" + "".join(f"{h:>16}" for h in head[1:]))
    for name in args.only or WORKLOADS:
        m = measure(name, args.repeats, with_finesse)
        ms_pt, ms_start = m["modesim"]
        row = f"{name:<28}{ms_pt * 1e3:16.4f}"
        if with_finesse:
            f_pt, f_start = m["finesse"]
            row += f"{f_pt * 1e3:16.4f}{f_pt / ms_pt:16.2f}{ms_start:16.3f}{f_start:16.3f}"
        else:
            row += f"{'':>16}{'':>16}{ms_start:16.3f}"
        print(row, flush=True)


if __name__ == "__main__":
    main()
