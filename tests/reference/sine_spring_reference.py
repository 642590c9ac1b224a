"""Reference for tests/e2e/components.rs: the paper's closed loop (section IV, LQR with Q = I,
R = 0.1) with a user law F = -k sin(theta) - c theta_dot at the pivot, entering through the
inverse mass matrix (E = [0, 1.0352, 0, 10.352], as in problems/paper-simulation-physical.toml),
from theta0 = 0.2 rad over 4 s; J = int x'x + u'u dt integrated exactly with the state (an extra
state of the integrator, as codesign integrates a nonlinear loop's cost).

Run from the repository root with numpy/scipy installed:
    python tests/reference/sine_spring_reference.py
"""
import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import solve_continuous_are

A = np.array([[0.0, 1.0, 0.0, 0.0],
              [0.0, -0.1739, 2.1326, -0.2899],
              [0.0, 0.0, 0.0, 1.0],
              [0.0, -0.3106, 21.3261, -0.5176]])
B = np.array([[0.0], [0.5797], [0.0], [1.0352]])
E = np.array([0.0, 1.0352, 0.0, 10.352])
Q, R = np.eye(4), np.array([[0.1]])
P = solve_continuous_are(A, B, Q, R)
K = np.linalg.solve(R, B.T @ P)
c = 0.05
t = np.linspace(0.0, 4.0, 2001)

for k in [0.0, 0.5, 1.0, 1.5]:
    def rhs(_t, z):
        x = z[:4]
        u = -K @ x
        tau = -k * np.sin(x[2]) - c * x[3]
        return np.concatenate([A @ x + B @ u + E * tau, [x @ x + u @ u]])
    sol = solve_ivp(rhs, (0.0, 4.0), [0.0, 0.0, 0.2, 0.0, 0.0], t_eval=t, rtol=1e-12, atol=1e-14, method="DOP853")
    x = sol.y[:4]
    J = sol.y[4, -1]
    u = -(K @ x)
    rms = np.sqrt(np.trapezoid(u[0] ** 2, t) / 4.0)
    print(f"({k!r}, {float(J)!r}),  // theta(4) = {float(x[2, -1])!r}, rms u (trapezoid) = {float(rms)!r}")
