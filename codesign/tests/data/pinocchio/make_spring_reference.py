"""Reference for codesign/tests/urdf_components.rs: a torsion spring at a joint of the URDF double
pendulum, computed with Pinocchio and scipy (no codesign code). Writes spring_reference.json.

Run from the repository root (needs `pip install pin==4.1.0 scipy`):

    python codesign/tests/data/pinocchio/make_spring_reference.py

The double pendulum (problems/robots/double_pendulum) hangs down with its elbow bent: q0 =
(pi + a, Q2), gravity -z, with a such that the unactuated joint1 carries no gravity torque (only
joint2 is actuated: an acrobot); the URDF's damping 0.05 N m s/rad acts at both joints as -D v.
The controller applies its feed-forward only (zero gain): u = u0 = g(q0)[joint2].

- `trial`: a spring -K2 (q2 - Q2) at joint2, released from q = q0 + (0.3, 0.2) at rest, integrated
  with scipy's DOP853 (rtol 1e-12) through pinocchio.aba with tau = S u0 - D v + tau_spring,
  sampled every DT over HORIZON.
- `linearisation`: a preloaded spring -K1 (q1 - q1_rest), q1_rest = q0[0] + Q1_OFFSET, at the unactuated joint1 (its static
  torque at q0 is not an equilibrium torque: the linearisation must include the accelerations it
  causes, through dM^-1/dq), about (q0, v = 0) with tau0 = S u0 + tau_spring(q0):
  A = [[0, I], [ddq_dq + Minv dtau_spring/dq, ddq_dv - Minv D]] from computeABADerivatives, and
  E = [[0], [Minv]] (generalised forces) and B = E S.
"""

import json
import os

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", "..", "..", ".."))
URDF = os.path.join(ROOT, "problems", "robots", "double_pendulum", "double_pendulum.urdf")
K2 = 0.2  # N m/rad, spring at joint2 (trial)
K1 = 0.3  # N m/rad, preloaded spring at joint1 (linearisation)
Q1_OFFSET = 0.2  # rad, its rest angle from q0
Q2 = 0.5  # rad, the elbow's bend at the operating point
HORIZON = 2.0
DT = 0.01


def sym(m):
    m = np.array(m)
    return np.triu(m) + np.triu(m, 1).T


def main():
    model = pin.buildModelFromUrdf(URDF)
    data = model.createData()
    assert [model.names[i] for i in range(1, model.njoints)] == ["joint1", "joint2"]
    D = np.diag(model.damping)
    a = brentq(
        lambda a: pin.computeGeneralizedGravity(model, data, np.array([np.pi + a, Q2]))[0],
        -1.0, 1.0, xtol=1e-15, rtol=1e-15)
    q0 = np.array([np.pi + a, Q2])
    g0 = np.array(pin.computeGeneralizedGravity(model, data, q0))
    u0 = g0[1]  # joint2 actuated
    S = np.array([0.0, 1.0])

    def rhs(_t, x):
        q, v = x[:2], x[2:]
        tau = S * u0 - D @ v + np.array([0.0, -K2 * (q[1] - Q2)])
        return np.concatenate([v, pin.aba(model, data, q, v, tau)])

    x0 = np.array([q0[0] + 0.3, q0[1] + 0.2, 0.0, 0.0])
    t = np.linspace(0.0, HORIZON, int(round(HORIZON / DT)) + 1)
    sol = solve_ivp(rhs, (0.0, HORIZON), x0, t_eval=t, rtol=1e-12, atol=1e-14, method="DOP853")
    assert sol.success

    q1_rest = q0[0] + Q1_OFFSET
    tau_spring = np.array([-K1 * (q0[0] - q1_rest), 0.0])
    tau0 = S * u0 + tau_spring
    v0 = np.zeros(2)
    pin.computeABADerivatives(model, data, q0, v0, tau0)
    minv = sym(data.Minv)
    dtau_dq = np.diag([-K1, 0.0])
    A = np.zeros((4, 4))
    A[:2, 2:] = np.eye(2)
    A[2:, :2] = np.array(data.ddq_dq) + minv @ dtau_dq
    A[2:, 2:] = np.array(data.ddq_dv) - minv @ D
    E = np.zeros((4, 2))
    E[2:, :] = minv
    B = E @ S.reshape(2, 1)
    out = dict(
        pinocchio=pin.__version__,
        urdf="problems/robots/double_pendulum/double_pendulum.urdf",
        q0=q0.tolist(),
        u0=[float(u0)],
        trial=dict(k=K2, q_rest=Q2, x0=x0.tolist(), dt=DT, horizon=HORIZON, t=t.tolist(), x=sol.y.T.tolist()),
        linearisation=dict(k=K1, q_rest=q1_rest, tau0=tau0.tolist(), a=A.tolist(), b=B.tolist(),
                           e=E.tolist()),
    )
    with open(os.path.join(HERE, "spring_reference.json"), "w") as f:
        json.dump(out, f, indent=None, separators=(",", ":"))
        f.write("\n")
    print("q0 =", q0, "u0 =", u0, " x(T) =", sol.y[:, -1])


if __name__ == "__main__":
    main()
