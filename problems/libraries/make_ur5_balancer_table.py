"""Torque curve of one spring balancer unit at the UR5's shoulder: ur5_shoulder_balancer_unit.csv.

Run from the repository root (needs numpy; Pinocchio only to size the unit, `pip install pin`):

    python problems/libraries/make_ur5_balancer_table.py

The mechanism, in the shoulder's plane: an extension spring (stiffness KS, free length L0) from a
post fixed to the shoulder housing, at distance B from the shoulder axis, to a point on the upper
arm at distance A from the axis. With the spring length L(q) = sqrt(A^2 + B^2 - 2 A B cos psi),
psi = q + delta + pi/2 the angle between the two arms of the mechanism, its potential is
V = KS (L - L0)^2 / 2 and its torque about the joint tau = -dV/dq = -KS (L - L0) A B sin(psi) / L
(virtual work; no codesign code involved). With L0 = 0 the unit would balance a sinusoidal
gravity torque exactly; a real spring's free length L0 > 0 makes the balance imperfect, most so
where the spring is short.

The UR5's shoulder gravity torque with the elbow and wrists held at the pose of
problems/ur5-*.toml (elbow 1.0 rad, wrists -pi/2) is sinusoidal in the shoulder angle,
g(q) = C cos(q + delta); Pinocchio gives C and delta here. The unit is sized so that UNITS_TO_BALANCE
of them carry it (KS A B = |C| / UNITS_TO_BALANCE), and the post is placed at the angle that puts
the unit's torque in phase with gravity.

The table covers the shoulder's working range and the joint's zero (codesign linearises a table
law there), every 0.01 rad, rounded to 0.1 mN m like a bench readout.
"""

import os

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
URDF = os.path.join(ROOT, "problems", "robots", "ur5", "ur5_robot.urdf")
POSE = {"elbow_joint": 1.0, "wrist_1_joint": -np.pi / 2, "wrist_2_joint": -np.pi / 2}
A = 0.08  # m, arm attachment from the shoulder axis
B = 0.25  # m, post from the shoulder axis
L0 = 0.03  # m, spring free length
UNITS_TO_BALANCE = 2.0
Q = np.round(np.arange(-2.2, 0.4 + 1e-9, 0.01), 2)


def shoulder_gravity():
    """C, delta of g(q) = C cos(q + delta) for the shoulder lift joint at POSE (Pinocchio)."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(URDF)
    data = model.createData()
    names = [model.names[i] for i in range(1, model.njoints)]
    lift = names.index("shoulder_lift_joint")
    qs = np.linspace(-np.pi, np.pi, 73)
    g = []
    for q in qs:
        x = pin.neutral(model)
        for j, v in POSE.items():
            x[names.index(j)] = v
        x[lift] = q
        g.append(pin.computeGeneralizedGravity(model, data, x)[lift])
    # least squares g = c1 cos q + c2 sin q  =>  C cos(q + delta), C = |c|, delta = atan2(-c2, c1)
    basis = np.column_stack([np.cos(qs), np.sin(qs)])
    (c1, c2), res, *_ = np.linalg.lstsq(basis, np.array(g), rcond=None)
    fit = basis @ np.array([c1, c2])
    assert np.max(np.abs(fit - g)) < 1e-9, "the shoulder gravity torque is sinusoidal"
    return float(np.hypot(c1, c2)), float(np.arctan2(-c2, c1))


def unit_torque(q, ks, delta):
    """One unit's torque about the shoulder axis (N m)."""
    psi = q + delta + np.pi / 2
    length = np.sqrt(A * A + B * B - 2 * A * B * np.cos(psi))
    return -ks * (length - L0) * A * B * np.sin(psi) / length


def main():
    c, delta = shoulder_gravity()
    c_load, delta_load = c, delta
    # g(q) = C cos(q + delta) is the torque the motor supplies; a balancer supplying it has
    # torque C cos(q + delta) = -KS A B sin(psi) with psi = q + delta + pi/2 (L0 = 0): KS A B = -C
    # when C < 0, or flip the mechanism (psi + pi) when C > 0.
    if c > 0:
        c, delta = -c, delta + np.pi
    ks = abs(c) / (UNITS_TO_BALANCE * A * B)
    tau = unit_torque(Q, ks, delta)
    path = os.path.join(HERE, "ur5_shoulder_balancer_unit.csv")
    with open(path, "w") as f:
        f.write("# One spring balancer unit at the UR5 shoulder (torque about the joint axis):\n")
        f.write(f"# spring {ks:.1f} N/m, free length {L0} m, from a post at {B} m to the arm at\n")
        f.write(f"# {A} m from the axis (make_ur5_balancer_table.py). q in rad, force in N m;\n")
        f.write(f"# {UNITS_TO_BALANCE:g} units would balance the arm's gravity torque\n")
        f.write(f"# {c_load:.4f} cos(q {delta_load:+.4f}) N m if the springs had zero free length.\n")
        f.write("q,force\n")
        for q, t in zip(Q, tau):
            f.write(f"{q:.2f},{t:.4f}\n")
    print(f"C = {c_load:.6f} N m, delta = {delta:.6f} rad, KS = {ks:.3f} N/m; wrote {path}")


if __name__ == "__main__":
    main()
