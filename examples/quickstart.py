"""codesign from Python: classify a recording, rank components, run a study, plot.

Run from anywhere after `pip install .` (pandas and matplotlib are optional):

    python examples/quickstart.py [OUTPUT_DIR]

It writes OUTPUT_DIR/portrait.png (default: out/quickstart) and prints what it found.
"""

import sys
from pathlib import Path

import numpy as np

import codesign

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "out" / "quickstart"

# The paper's cart-pole (section IV): state (x, xdot, theta, thetadot), force input.
A = [
    [0.0, 1.0, 0.0, 0.0],
    [0.0, -0.1739, 2.1326, -0.2899],
    [0.0, 0.0, 0.0, 1.0],
    [0.0, -0.3106, 21.3261, -0.5176],
]
B = [[0.0], [0.5797], [0.0], [1.0352]]


def main() -> None:
    print(f"codesign {codesign.__version__}")

    # 1-2. A recorded free swing (time in s, angle in degrees): load it with numpy and classify
    # it from the sample of peak velocity on, as the paper does for experiments.
    rec = np.genfromtxt(ROOT / "tests/fixtures/fit_free_swing_01.csv", delimiter=",", names=True)
    fit = codesign.fit(rec["t"], rec["angle_deg"], q_name="angle_deg", from_peak_velocity=True)
    costs = sorted(fit["costs"].items(), key=lambda kv: kv[1])
    print(f"recording: {fit['best']} ({fit['rule']}); C:", ", ".join(f"{k} {v:.3g}" for k, v in costs))
    spiral = fit["params"]["spiral"]
    print(f"  spiral: chi = {spiral['chi']:.4f} 1/s, w = {spiral['w']:.4f} rad/s")

    # 3. Components that render that class at an angular DoF.
    ranked = codesign.components(fit["best"], angular=True)["suggestions"]
    print("components:", ", ".join(s["component"] for s in ranked[:3]))

    # 4-5. The paper's simulation study: LQR cart-pole, a spring on the pendulum's DoF.
    result = codesign.run(ROOT / "problems/paper-simulation.toml")
    study = result["studies"][0]
    opt = study["optimum"]
    print(
        f"study: baseline {study['baseline']['class']}, optimum {study['parameter']} = "
        f"{opt['value']:.3f} (J {opt['reduction_pct']:.1f}% lower), "
        f"acceptable range {study['acceptable_range']}"
    )

    # The controller it held fixed, re-derived with codesign.lqr (python-control's conventions).
    k, _, e = codesign.lqr(A, B, np.eye(4), 0.1)
    print("LQR gain K =", np.round(k, 4), "closed-loop eigenvalues:", np.round(e, 3))

    try:
        frames = codesign.to_frames(result)
        print(frames["sweep"][["value", "row_J", "row_class", "feasible"]].drop_duplicates())
    except ImportError:
        print("(pip install pandas for DataFrames of the sweep and the trials)")

    try:
        import matplotlib

        matplotlib.use("Agg")
        families = ["spiral", "centre", "improper"]
        ax = codesign.plot_portrait(fit, families=families, whole_record=True)
        OUT.mkdir(parents=True, exist_ok=True)
        ax.figure.savefig(OUT / "portrait.png", dpi=120)
        print(f"figure: {OUT / 'portrait.png'}")
    except ImportError:
        print("(pip install codesign[plot] for the portrait figure)")


if __name__ == "__main__":
    main()
