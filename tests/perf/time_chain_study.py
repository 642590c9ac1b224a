"""Times `codesign run` on an N-mass `mechanical` chain's damper study (default N = 150: 300
states, one input). Not a test: CI does not run it; the figure goes in docs/limits.md.

    cargo build --release -p codesign-cli
    python3 tests/perf/time_chain_study.py [N ...] [--jobs J] [--horizon S] [--repeat R]

The problem is the one `tests/e2e/size.rs` (`chain_problem`) writes: `n` unit masses, fixed to
the ground at m1, 40 N/m and 0.2 N s/m between neighbours, LQR on the motor at m1 (Q = diag(10
for positions, 1 for velocities), R = 0.1), the last mass 5 cm off, a linear damper at the last
mass over the grid c = 0, 1, 2 N s/m (bounds [0, 4]) and a search of at most 4 evaluations;
dt = 0.01 s, horizon 5 s here (2 s in the e2e test). Prints the wall time of each run (the best
of `--repeat`) and the run's own `timing` section.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def tri(n, diag, off, ground):
    rows = []
    for i in range(n):
        row = []
        for j in range(n):
            if i == j:
                v = diag * (1.0 if i in (0, n - 1) else 2.0) + (ground if i == 0 else 0.0)
            elif abs(i - j) == 1:
                v = -off
            else:
                v = 0.0
            row.append(repr(float(v)))
        rows.append("[" + ", ".join(row) + "]")
    return "[" + ",\n  ".join(rows) + "]"


def chain_problem(n, horizon):
    dofs = ", ".join(f'"m{i}"' for i in range(1, n + 1))
    inputs = ", ".join("[1.0]" if i == 0 else "[0.0]" for i in range(n))
    q = "[" + ", ".join(["10.0"] * n + ["1.0"] * n) + "]"
    mass = "[" + ", ".join(["1.0"] * n) + "]"
    return (
        f'name = "chain{n}"\nseed = 5\n\n[plant]\nkind = "mechanical"\ndofs = [{dofs}]\n'
        f"mass = {mass}\nstiffness = {tri(n, 40.0, 40.0, 40.0)}\ndamping = {tri(n, 0.2, 0.2, 0.0)}\n"
        f"input = [{inputs}]\n\n[controller]\nkind = \"lqr\"\nq = {q}\nr = [[0.1]]\n\n"
        f"[simulation]\nhorizon = {float(horizon)!r}\ndt = 0.01\n\n"
        f'[[disturbance]]\nname = "m{n} offset"\ninitial = {{ m{n} = 0.05 }}\n\n'
        f"[cost]\nstate_weight = {q}\ninput_weight = 0.1\n\n"
        f'[[study]]\ndof = "m{n}"\ncomponent = "linear_damper"\n'
        'parameter = { name = "c", grid = [0.0, 1.0, 2.0], bounds = [0.0, 4.0] }\n'
        "search = { max_evals = 4 }\n"
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("masses", nargs="*", type=int, default=[150])
    ap.add_argument("--jobs", type=int, default=None)
    ap.add_argument("--horizon", type=float, default=5.0)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "codesign"))
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        for n in a.masses:
            path = os.path.join(d, f"chain{n}.toml")
            with open(path, "w") as f:
                f.write(chain_problem(n, a.horizon))
            cmd = [a.bin, "run", path, "--json", "--quiet", "--out", os.path.join(d, "out")]
            if a.jobs:
                cmd += ["--jobs", str(a.jobs)]
            best, result = None, None
            for _ in range(a.repeat):
                t0 = time.perf_counter()
                p = subprocess.run(cmd, capture_output=True, text=True)
                wall = time.perf_counter() - t0
                if p.returncode != 0:
                    sys.exit(f"chain{n}: exit {p.returncode}: {p.stderr}")
                best = wall if best is None else min(best, wall)
                result = json.loads(p.stdout)
            opt = result["studies"][0]["optimum"]
            print(
                f"chain{n} ({2 * n} states): {best:.2f} s wall"
                f" (jobs {a.jobs or 'default'}, horizon {a.horizon} s);"
                f" optimum c = {opt['value']:.4g}, J = {opt['J']:.6g};"
                f" timing {json.dumps(result.get('timing'))}"
            )


if __name__ == "__main__":
    main()
