"""Reference for the shipped problems/ur5-pick-and-place.toml (tests/e2e/task_trials.rs): the
torque Pinocchio's RNEA says the pick-and-place reference needs at the UR5's shoulder, and the
least-squares preloaded spring of it. No codesign code. Writes pick_place_reference.json.

Run from the repository root (needs `pip install pin==4.1.0`):

    python codesign/tests/data/pinocchio/make_pick_place_reference.py

The reference: minimum-jerk moves q(s) = q0 + (q1 - q0)(10 s^3 - 15 s^4 + 6 s^5) through the
waypoints below on shoulder_lift_joint and elbow_joint, every other joint held at the operating
point (shoulder -1, elbow 1, wrists -pi/2, -pi/2). The needed torque is
tau(t) = rnea(q_ref, qd_ref, qdd_ref) (the URDF's damping is zero). The spring at the shoulder
gives -t0 - k (q - q_pose), q_pose = -1, so the motor's shoulder torque is
u = tau + t0 + k (q - q_pose), and the spring minimising int u^2 dt is the least-squares fit
tau ~ -t0 - k (q - q_pose) on the trapezoid rule over the task (DT grid).
"""

import json
import os

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", "..", "..", ".."))
URDF = os.path.join(ROOT, "problems", "robots", "ur5", "ur5_robot.urdf")
Q0 = {"shoulder_lift_joint": -1.0, "elbow_joint": 1.0, "wrist_1_joint": -1.5708, "wrist_2_joint": -1.5708}
WAYPOINTS = {
    "shoulder_lift_joint": [[0.0, -1.0], [1.0, -0.6], [1.5, -0.6], [2.5, -1.0], [3.0, -1.0]],
    "elbow_joint": [[0.0, 1.0], [1.0, 0.5], [1.5, 0.5], [2.5, 1.0], [3.0, 1.0]],
}
Q_POSE = -1.0
DURATION = 3.0
DT = 0.001


def minimum_jerk(points, t):
    for (t0, q0), (t1, q1) in zip(points, points[1:]):
        if t <= t1:
            h = t1 - t0
            s = (t - t0) / h
            d = q1 - q0
            return (q0 + d * (10 * s**3 - 15 * s**4 + 6 * s**5),
                    d * (30 * s**2 - 60 * s**3 + 30 * s**4) / h,
                    d * (60 * s - 180 * s**2 + 120 * s**3) / h**2)
    return points[-1][1], 0.0, 0.0


def main():
    model = pin.buildModelFromUrdf(URDF)
    data = model.createData()
    names = [model.names[i] for i in range(1, model.njoints)]
    sh = names.index("shoulder_lift_joint")
    ts = np.arange(0.0, DURATION + DT / 2, DT)
    q_sh, tau_sh, tau_all = [], [], []
    for t in ts:
        q = np.array([Q0.get(n, 0.0) for n in names])
        v = np.zeros(len(names))
        a = np.zeros(len(names))
        for n, pts in WAYPOINTS.items():
            i = names.index(n)
            q[i], v[i], a[i] = minimum_jerk(pts, t)
        tau = pin.rnea(model, data, q, v, a)
        q_sh.append(q[sh])
        tau_sh.append(tau[sh])
        tau_all.append(tau.copy())
    q_sh, tau_sh, tau_all = np.array(q_sh), np.array(tau_sh), np.array(tau_all)
    w = np.full(len(ts), DT)
    w[0] = w[-1] = DT / 2
    # tau ~ c0 + c1 (q - q_pose): t0 = -c0, k = -c1
    X = np.stack([np.ones_like(q_sh), q_sh - Q_POSE], axis=1)
    sw = np.sqrt(w)
    c, *_ = np.linalg.lstsq(X * sw[:, None], tau_sh * sw, rcond=None)
    rms = np.sqrt((w[:, None] * tau_all**2).sum(axis=0) / DURATION)
    resid = tau_sh - X @ c
    out = {
        "source": "pinocchio %s rnea, problems/robots/ur5/ur5_robot.urdf" % pin.__version__,
        "waypoints": WAYPOINTS,
        "q_pose": Q_POSE,
        "duration": DURATION,
        "dt": DT,
        "t0": -c[0],
        "k": -c[1],
        "joints": names,
        "rms_needed": dict(zip(names, rms.tolist())),
        "rms_shoulder_with_spring": float(np.sqrt((w * resid**2).sum() / DURATION)),
    }
    with open(os.path.join(HERE, "pick_place_reference.json"), "w") as f:
        json.dump(out, f, indent=1)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
