"""Reference values for codesign's exact J and its gradient on the paper's system (issue 22).

The paper study (problems/paper-simulation.toml) with settle_weight = 0 and horizon = "infinite":
J(k) = x0' P x0 exactly, for the theta-row spring k (A[3, 2] -= k), cost weights Q = I, R = 1,
the LQR designed with Q = I, R = 0.1, x0 = (0, 0, 0.2, 0).

- "continuous": continuous feedback, the problem's fixed gain (CARE on the unadapted plant):
  Acl' P + P Acl + Q + K' R K = 0.
- "sampled_50hz": sample_rate = 50 (ZOH) with the same (CARE) gain held between samples; the exact
  sampled-data cost is x0' P x0 with P = Phi' P Phi + Z' Wd Z (Stein), Wd Van Loan's hold-interval
  cost of diag(Q, R), Z = [I; -K].
- "codesign_*": the same with the LQR re-designed on the adapted plant at every k ("_dare": the
  controller's `discrete = true`, the gain from the DARE of the ZOH plant).
- "codesign_continuous_window_4s": the co-designed continuous loop's J over the 4 s window only
  (problems/paper-simulation-window.toml), x0' (P - e^{Acl' T} P e^{Acl T}) x0.
- "dJ_dk": central differences (step 1e-4) of these closed forms: an independent check of the
  tool's exact gradients.

Run: /work/pyvenv/bin/python tests/reference/exact_cost.py > tests/reference/exact_cost.json
"""
import json

import numpy as np
import scipy.linalg as sl

A = np.array([[0, 1, 0, 0], [0, -0.1739, 2.1326, -0.2899], [0, 0, 0, 1], [0, -0.3106, 21.3261, -0.5176]])
B = np.array([[0], [0.5797], [0], [1.0352]])
Q_LQR, R_LQR = np.eye(4), np.array([[0.1]])
Q, R = np.eye(4), np.array([[1.0]])
x0 = np.array([0, 0, 0.2, 0])
H = 1.0 / 50.0


def adapted(k):
    a = A.copy()
    a[3, 2] -= k
    return a


def zoh(a, b, h):
    n, m = b.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n] = a
    big[:n, n:] = b
    e = sl.expm(big * h)
    return e[:n, :n], e[:n, n:]


def care_gain(a):
    x = sl.solve_continuous_are(a, B, Q_LQR, R_LQR)
    return np.linalg.solve(R_LQR, B.T @ x)


def dare_gain(a):
    ad, bd = zoh(a, B, H)
    x = sl.solve_discrete_are(ad, bd, Q_LQR, R_LQR)
    return np.linalg.solve(R_LQR + bd.T @ x @ bd, bd.T @ x @ ad)


def j_continuous(a, k_gain):
    acl = a - B @ k_gain
    p = sl.solve_continuous_lyapunov(acl.T, -(Q + k_gain.T @ R @ k_gain))
    return float(x0 @ p @ x0)


def j_sampled(a, k_gain):
    n, m = B.shape
    mc = np.zeros((n + m, n + m))
    mc[:n, :n] = a
    mc[:n, n:] = B
    w = sl.block_diag(Q, R)
    vl = np.zeros((2 * (n + m), 2 * (n + m)))
    vl[: n + m, : n + m] = -mc.T
    vl[: n + m, n + m :] = w
    vl[n + m :, n + m :] = mc
    f = sl.expm(vl * H)
    f12, f22 = f[: n + m, n + m :], f[n + m :, n + m :]
    wd = f22.T @ f12
    wd = 0.5 * (wd + wd.T)
    phi, gam = f22[:n, :n], f22[:n, n:]
    z = np.vstack([np.eye(n), -k_gain])
    p = sl.solve_discrete_lyapunov((phi - gam @ k_gain).T, z.T @ wd @ z)
    return float(x0 @ p @ x0)


def j_window(a, k_gain, t_end=4.0):
    acl = a - B @ k_gain
    p = sl.solve_continuous_lyapunov(acl.T, -(Q + k_gain.T @ R @ k_gain))
    e = sl.expm(acl * t_end)
    return float(x0 @ (p - e.T @ p @ e) @ x0)


K_C = care_gain(A)
K_D = dare_gain(A)
CASES = {
    "continuous": lambda k: j_continuous(adapted(k), K_C),
    "sampled_50hz": lambda k: j_sampled(adapted(k), K_C),
    "codesign_continuous": lambda k: j_continuous(adapted(k), care_gain(adapted(k))),
    "codesign_sampled_50hz": lambda k: j_sampled(adapted(k), care_gain(adapted(k))),
    "codesign_sampled_50hz_dare": lambda k: j_sampled(adapted(k), dare_gain(adapted(k))),
    "codesign_continuous_window_4s": lambda k: j_window(adapted(k), care_gain(adapted(k))),
}
out = {"gain_care": K_C.ravel().tolist(), "gain_dare_50hz": K_D.ravel().tolist()}
for name, f in CASES.items():
    rows = {}
    for k in [0.0, 3.0, 6.0, 9.0, 12.0, 15.0]:
        e = 1e-4
        rows[str(k)] = {"J": f(k), "dJ_dk": (f(k + e) - f(k - e)) / (2 * e)}
    out[name] = rows
print(json.dumps(out, indent=1))
