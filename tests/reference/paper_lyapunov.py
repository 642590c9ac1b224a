"""Reference values for codesign's infinite-horizon cost on the paper's system (issue 10).

J_inf(k) = x0' P x0 with (A - B K - k E43)' P + P (A - B K - k E43) + Q + K' R K = 0,
Q = I, R = 1 (the cost weights of problems/paper-simulation*.toml), K the paper's LQR gain
(Q = I, R = 0.1), x0 = (0, 0, 0.2, 0). Run: python tests/reference/paper_lyapunov.py
"""
import json

import numpy as np
import scipy.linalg as sl

A = np.array([[0, 1, 0, 0], [0, -0.1739, 2.1326, -0.2899], [0, 0, 0, 1], [0, -0.3106, 21.3261, -0.5176]])
B = np.array([[0], [0.5797], [0], [1.0352]])
K = np.array([[-3.16228, -6.59902, 66.48990, 14.80103]])
x0 = np.array([0, 0, 0.2, 0])
out = {}
for k in [0.0, 3.0, 6.0, 9.0, 12.0, 15.0]:
    a = A.copy()
    a[3, 2] -= k
    acl = a - B @ K
    q = np.eye(4) + K.T @ K
    p = sl.solve_continuous_lyapunov(acl.T, -q)
    out[str(k)] = {
        "J_inf": float(x0 @ p @ x0),
        "spectral_abscissa": float(max(np.linalg.eigvals(acl).real)),
    }
print(json.dumps(out, indent=1))
