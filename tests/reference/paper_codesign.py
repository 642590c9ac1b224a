"""Reference for the global search (issue 22): the paper's study in co-design mode.

At every k the LQR is re-designed on the adapted plant A - k E43 (Q = I, R = 0.1, the
controller of problems/paper-simulation*.toml); the cost is the infinite-horizon quadratic part
of eq (6) with the cost weights Gamma = I, gamma = 1 and no settling term:
J(k) = x0' P x0, (A_k - B K_k)' P + P (A_k - B K_k) + I + K_k' K_k = 0, x0 = (0, 0, 0.2, 0).
The admissible set keeps the decay rate (minus the spectral abscissa) at least a quarter of the
baseline's (the default constraint); in [0, 30] it is two intervals. Writes the intervals, the
bounded minimum of J and a scan of J(k) to paper_codesign.json.

Run: python tests/reference/paper_codesign.py
"""
import json
import os

import numpy as np
import scipy.linalg as sl
import scipy.optimize as so

A = np.array([[0, 1, 0, 0], [0, -0.1739, 2.1326, -0.2899], [0, 0, 0, 1], [0, -0.3106, 21.3261, -0.5176]])
B = np.array([[0], [0.5797], [0], [1.0352]])
X0 = np.array([0, 0, 0.2, 0])
Q_LQR, R_LQR = np.eye(4), np.array([[0.1]])
LO, HI = 0.0, 30.0


def loop(k):
    a = A.copy()
    a[3, 2] -= k
    x = sl.solve_continuous_are(a, B, Q_LQR, R_LQR)
    gain = np.linalg.solve(R_LQR, B.T @ x)
    return a - B @ gain, gain


def j_inf(k):
    acl, gain = loop(k)
    p = sl.solve_continuous_lyapunov(acl.T, -(np.eye(4) + gain.T @ gain))
    return float(X0 @ p @ X0)


def decay(k):
    return float(-max(np.linalg.eigvals(loop(k)[0]).real))


MIN_DECAY = 0.25 * decay(0.0)
ks = np.linspace(LO, HI, 3001)
ok = np.array([decay(k) >= MIN_DECAY for k in ks])
intervals = []
i = 0
while i < len(ks):
    if not ok[i]:
        i += 1
        continue
    j = i
    while j + 1 < len(ks) and ok[j + 1]:
        j += 1
    ends = []
    for (a, b, inside) in [(ks[i - 1], ks[i], False), (ks[j], ks[min(j + 1, len(ks) - 1)], True)]:
        if (inside and j == len(ks) - 1) or (not inside and i == 0):
            ends.append(float(ks[j] if inside else ks[i]))
        else:
            ends.append(float(so.brentq(lambda k: decay(k) - MIN_DECAY, a, b, xtol=1e-12)))
    intervals.append(ends)
    i = j + 1
best = None
for lo, hi in intervals:
    grid = np.linspace(lo, hi, 201)
    jv = [j_inf(k) for k in grid]
    m = int(np.argmin(jv))
    if 0 < m < len(grid) - 1:
        r = so.minimize_scalar(j_inf, bounds=(grid[m - 1], grid[m + 1]), method="bounded",
                               options={"xatol": 1e-9})
        cand = (float(r.x), float(r.fun))
    else:
        cand = (float(grid[m]), float(jv[m]))
    if best is None or cand[1] < best[1]:
        best = cand
out = {
    "min_decay_rate": MIN_DECAY,
    "intervals": intervals,
    "k_opt": best[0],
    "J_opt": best[1],
    "scan": {f"{k:.1f}": j_inf(k) for k in np.arange(0.0, 30.01, 3.0)},
}
path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "paper_codesign.json")
with open(path, "w") as f:
    json.dump(out, f, indent=1)
    f.write("\n")
print(json.dumps(out, indent=1))
