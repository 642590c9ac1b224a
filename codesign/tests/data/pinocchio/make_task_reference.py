"""Reference values for the inverse dynamics along task references (codesign/tests/task_dynamics.rs),
computed with Pinocchio and numpy, independently of codesign.

Run from the repository root (needs `pip install pin==4.1.0`; CI does not run this, it reads the
committed JSON):

    python codesign/tests/data/pinocchio/make_task_reference.py

It writes `task_reference.json` beside this script with, for each case, the reference written as
in a problem file's [task] table, and every 0.05 s over the task (and at a few times between):
the joint positions, velocities and accelerations of the reference (minimum-jerk waypoints by
the closed form of DESIGN.md, expressions by their analytic derivatives), the torque the
reference needs, tau = pin.rnea(q, v, a) + D v (the URDF's joint damping, which Pinocchio's
RNEA leaves out), and the gravity torque pin.computeGeneralizedGravity(q):

- `ur5`: the UR5 (problems/robots/ur5) at the pose of problems/ur5-shoulder-spring.toml, a
  pick-and-place cycle on the shoulder and the elbow (minimum-jerk waypoints);
- `double_pendulum`: the double pendulum (problems/robots/double_pendulum, damping 0.05 N m s/rad)
  swinging both joints (expressions in t).
"""

import json
import os

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", "..", "..", ".."))


def minimum_jerk(points, t):
    """q, qd, qdd of minimum-jerk moves through [t_i, q_i], at rest outside."""
    ts = [p[0] for p in points]
    qs = [p[1] for p in points]
    if t <= ts[0]:
        return qs[0], 0.0, 0.0
    if t >= ts[-1]:
        return qs[-1], 0.0, 0.0
    i = max(k for k in range(len(ts) - 1) if ts[k] <= t)
    h = ts[i + 1] - ts[i]
    dq = qs[i + 1] - qs[i]
    s = (t - ts[i]) / h
    return (
        qs[i] + dq * (10 * s**3 - 15 * s**4 + 6 * s**5),
        dq * (30 * s**2 - 60 * s**3 + 30 * s**4) / h,
        dq * (60 * s - 180 * s**2 + 120 * s**3) / h**2,
    )


UR5_POSE = {"shoulder_lift_joint": -1.0, "elbow_joint": 1.0, "wrist_1_joint": -1.5708, "wrist_2_joint": -1.5708}
UR5_WAYPOINTS = {
    "shoulder_lift_joint": [[0.0, -1.0], [0.8, -0.4], [1.4, -0.4], [2.4, -1.2], [3.0, -1.0]],
    "elbow_joint": [[0.0, 1.0], [0.8, 0.3], [1.4, 0.3], [2.4, 1.3], [3.0, 1.0]],
}
W1, W2 = 2 * np.pi * 0.8, 3.0
PENDULUM_EXPRESSIONS = {
    "joint1": "0.5*sin(2*pi*0.8*t)",
    "joint2": "0.3*cos(3*t) - 0.3*exp(-t)",
}


def pendulum_reference(name, t):
    if name == "joint1":
        return 0.5 * np.sin(W1 * t), 0.5 * W1 * np.cos(W1 * t), -0.5 * W1**2 * np.sin(W1 * t)
    e = np.exp(-t)
    return (
        0.3 * np.cos(W2 * t) - 0.3 * e,
        -0.3 * W2 * np.sin(W2 * t) + 0.3 * e,
        -0.3 * W2**2 * np.cos(W2 * t) - 0.3 * e,
    )


def case(rel, duration, hold, reference):
    model = pin.buildModelFromUrdf(os.path.join(ROOT, rel))
    data = model.createData()
    names = [model.names[i] for i in range(1, model.njoints)]
    D = np.diag(model.damping)
    times = sorted(set([round(0.05 * k, 10) for k in range(int(duration / 0.05) + 1)] + [0.123, 1.777, 2.9]))
    rows = []
    for t in times:
        q = np.array([hold.get(n, 0.0) for n in names])
        v = np.zeros(model.nv)
        a = np.zeros(model.nv)
        for i, n in enumerate(names):
            r = reference(n, t)
            if r is not None:
                q[i], v[i], a[i] = r
        tau = np.array(pin.rnea(model, data, q, v, a)) + D @ v
        g = np.array(pin.computeGeneralizedGravity(model, data, q))
        rows.append(dict(t=t, q=q.tolist(), v=v.tolist(), a=a.tolist(), tau=tau.tolist(), gravity=g.tolist()))
    return dict(urdf=rel, joints=names, damping=list(model.damping), samples=rows)


def main():
    ur5 = case(
        "problems/robots/ur5/ur5_robot.urdf",
        3.0,
        UR5_POSE,
        lambda n, t: minimum_jerk(UR5_WAYPOINTS[n], t) if n in UR5_WAYPOINTS else None,
    )
    ur5.update(operating_point=UR5_POSE, waypoints=UR5_WAYPOINTS, duration=3.0)
    dp = case(
        "problems/robots/double_pendulum/double_pendulum.urdf",
        3.0,
        {},
        pendulum_reference,
    )
    dp.update(operating_point={}, expressions=PENDULUM_EXPRESSIONS, duration=3.0)
    out = dict(pinocchio=pin.__version__, ur5=ur5, double_pendulum=dp)
    with open(os.path.join(HERE, "task_reference.json"), "w") as f:
        json.dump(out, f)
        f.write("\n")


if __name__ == "__main__":
    main()
