#!/usr/bin/env python3
"""Side-by-side timing of codesign against the scipy reference pipeline (issue 26's targets).
Not a test: CI does not run it. Run on a quiet machine:

    cargo build --release --workspace
    python3 bench/side_by_side.py [--repeat 9] [--reference-repeat 1] [--python PYTHON]

It runs `bench/pyref_paper_sim.py` (numpy + scipy: the same work as
`problems/paper-simulation-window.toml`; a copy of the team's `shared/bench/pyref_paper_sim.py`)
and the `codesign` binary as whole processes, as a user runs them (`codesign run FILE --quiet
--out TMP`: the report folder written; the `no-write` column is `--no-write`, the same work
without the report), the best wall time of `--repeat` runs each, and prints one table: seconds,
the ratio to the reference and
the target ratio (window problem >= 3000x, default problem >= 2000x, `problems/ur5-explore.toml`
under half the reference's time when that file exists).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
BIN = os.path.join(ROOT, "target", "release", "codesign")


def best_of(cmd, repeat):
    """The best wall time (s) of `repeat` runs of `cmd` (from the repository root)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9, help="codesign runs per problem (best of)")
    ap.add_argument("--reference-repeat", type=int, default=1, help="reference runs (best of)")
    ap.add_argument("--python", default=sys.executable, help="the Python with numpy and scipy")
    ap.add_argument("--json", action="store_true", help="print the table as JSON")
    a = ap.parse_args()
    if not os.path.exists(BIN):
        sys.exit(f"{BIN}: not built (cargo build --release --workspace)")
    ref = best_of([a.python, os.path.join(ROOT, "bench", "pyref_paper_sim.py")], a.reference_repeat)
    cases = [
        ("paper-simulation-window", ["problems/paper-simulation-window.toml"], 3000.0, None),
        ("default (embedded paper-simulation)", [], 2000.0, None),
    ]
    if os.path.exists(os.path.join(ROOT, "problems", "ur5-explore.toml")):
        cases.append(("ur5-explore", ["problems/ur5-explore.toml"], None, 0.5))
    rows = [{"case": "scipy reference", "seconds": ref, "no_write": None, "ratio": 1.0,
             "target": None, "met": None}]
    out = tempfile.mkdtemp(prefix="codesign_bench_")
    for name, args, ratio_target, fraction_target in cases:
        s = best_of([BIN, "run", *args, "--quiet", "--out", out], a.repeat)
        nw = best_of([BIN, "run", *args, "--quiet", "--no-write"], a.repeat)
        ratio = ref / s
        if ratio_target is not None:
            target, met = f">= {ratio_target:.0f}x", ratio >= ratio_target
        else:
            target, met = f"<= {fraction_target} x reference", s <= fraction_target * ref
        rows.append({"case": name, "seconds": s, "no_write": nw, "ratio": ratio,
                     "target": target, "met": met})
    if a.json:
        print(json.dumps(rows, indent=1))
        return
    print(f"{'case':40} {'seconds':>10} {'no-write':>10} {'ratio':>9}  target")
    for r in rows:
        met = "" if r["met"] is None else ("  met" if r["met"] else "  NOT met")
        nw = "" if r["no_write"] is None else f"{r['no_write']:.4f}"
        print(f"{r['case']:40} {r['seconds']:10.4f} {nw:>10} {r['ratio']:8.0f}x  "
              f"{r['target'] or ''}{met}")


if __name__ == "__main__":
    main()
