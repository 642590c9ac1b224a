"""Reference values for codesign's rigid-body dynamics, computed with Pinocchio.

Run from the repository root (needs `pip install pin==4.1.0`; CI does not run this, it reads the
committed JSON files):

    python codesign/tests/data/pinocchio/make_reference.py

For every robot in ROBOTS it writes `<robot>.json` beside this script with, at seeded random
states inside the joint limits (joints whose file gives no range, lower >= upper, are drawn in
[-pi, pi], or [-0.1, 0.1] m for prismatic ones):

- `states`: q, v, a, tau and M(q) (crba, symmetrised), g(q) (computeGeneralizedGravity),
  rnea(q, v, a), aba(q, v, tau) (rigid body, no friction: Pinocchio's aba ignores damping),
  and the derivatives of forward dynamics *with* the URDF's passive joint friction
  tau_p = -D v - F tanh(v / EPS): computeABADerivatives at tau + tau_p, with
  ddq_dv -= Minv (D + F / EPS * (1 - tanh^2(v / EPS))), plus the resulting qdd;
- `operating_points`: q0, u0 = rnea(q0, 0, 0) and the linearisation about (q0, v = 0, u0) with
  every joint actuated: A = [[0, I], [ddq_dq, ddq_dv - Minv D]], B = [[0], [Minv]] (Coulomb
  friction left out, as codesign's URDF plant does by default).

Everything is in the tangent space: a continuous joint (nq = 2 in Pinocchio, (cos, sin)) is
its angle here.
"""

import json
import os

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", "..", "..", ".."))
EPS = 0.01  # codesign's default Coulomb smoothing (rad/s or m/s)
ROBOTS = {
    "double_pendulum": ("problems/robots/double_pendulum/double_pendulum.urdf", 5, 4),
    "ur5": ("problems/robots/ur5/ur5_robot.urdf", 5, 4),
    "allegro_hand": ("problems/robots/allegro_hand/allegro_right_hand.urdf", 3, 3),
    "kinova": ("problems/robots/kinova/kinova.urdf", 3, 3),
    "baxter": ("problems/robots/baxter/baxter.urdf", 3, 3),
    "panda": ("problems/robots/panda/panda.urdf", 3, 3),
    # the large fixed-base robots and the generated chain of tests/fixtures/urdf/
    # (make_fixtures.py): one state and two operating points each (the files grow as nv^2)
    "g1": ("tests/fixtures/urdf/g1_29dof_rev_1_0.urdf", 1, 2),
    "icub": ("tests/fixtures/urdf/icub.urdf", 1, 2),
    "talos": ("tests/fixtures/urdf/talos_full_v2.urdf", 1, 2),
    "chain40": ("tests/fixtures/urdf/chain40.urdf", 1, 2),
}


def joint_info(model):
    """Per movable joint: name, nq, index in q, index in v, range for sampling."""
    out = []
    for i in range(1, model.njoints):
        j = model.joints[i]
        name = model.names[i]
        lo = model.lowerPositionLimit[j.idx_q] if j.nq == 1 else -np.pi
        hi = model.upperPositionLimit[j.idx_q] if j.nq == 1 else np.pi
        prismatic = j.shortname().startswith("JointModelP")
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            lo, hi = (-0.1, 0.1) if prismatic else (-np.pi, np.pi)
        out.append(dict(name=name, nq=j.nq, iq=j.idx_q, iv=j.idx_v, lo=lo, hi=hi))
    return out


def to_config(model, info, theta):
    q = pin.neutral(model)
    for j, t in zip(info, theta):
        if j["nq"] == 1:
            q[j["iq"]] = t
        else:
            q[j["iq"]] = np.cos(t)
            q[j["iq"] + 1] = np.sin(t)
    return q


def sym(m):
    m = np.array(m)
    return np.triu(m) + np.triu(m, 1).T


def lst(x):
    return np.asarray(x).tolist()


def main():
    for robot, (rel, n_states, n_ops) in ROBOTS.items():
        path = os.path.join(ROOT, rel)
        model = pin.buildModelFromUrdf(path)
        data = model.createData()
        info = joint_info(model)
        nv = model.nv
        assert len(info) == nv, "one DoF per joint"
        D = np.diag(model.damping)
        F = np.array(model.friction)
        rng = np.random.default_rng(sum(map(ord, robot)))  # seeded by the name

        def sample():
            return np.array([rng.uniform(j["lo"], j["hi"]) for j in info])

        states = []
        for _ in range(n_states):
            theta = sample()
            q = to_config(model, info, theta)
            v = rng.uniform(-1.0, 1.0, nv)
            a = rng.uniform(-1.0, 1.0, nv)
            tau = rng.uniform(-1.0, 1.0, nv)
            M = sym(pin.crba(model, data, q))
            g = np.array(pin.computeGeneralizedGravity(model, data, q))
            rnea = np.array(pin.rnea(model, data, q, v, a))
            aba = np.array(pin.aba(model, data, q, v, tau))
            th = np.tanh(v / EPS)
            tau_p = -D @ v - F * th
            pin.computeABADerivatives(model, data, q, v, tau + tau_p)
            minv = sym(data.Minv)
            ddq_dq = np.array(data.ddq_dq)
            ddq_dv = np.array(data.ddq_dv) - minv @ (D + np.diag(F / EPS * (1.0 - th**2)))
            qdd = np.array(pin.aba(model, data, q, v, tau + tau_p))
            states.append(dict(q=lst(theta), v=lst(v), a=lst(a), tau=lst(tau),
                               mass_matrix=lst(M), gravity_torque=lst(g), rnea=lst(rnea),
                               aba=lst(aba), qdd=lst(qdd), ddq_dq=lst(ddq_dq),
                               ddq_dv=lst(ddq_dv), minv=lst(minv)))
        ops = []
        for _ in range(n_ops):
            theta = sample()
            q0 = to_config(model, info, theta)
            v0 = np.zeros(nv)
            u0 = np.array(pin.rnea(model, data, q0, v0, v0))
            pin.computeABADerivatives(model, data, q0, v0, u0)
            minv = sym(data.Minv)
            A = np.zeros((2 * nv, 2 * nv))
            A[:nv, nv:] = np.eye(nv)
            A[nv:, :nv] = data.ddq_dq
            A[nv:, nv:] = np.array(data.ddq_dv) - minv @ D
            B = np.zeros((2 * nv, nv))
            B[nv:, :] = minv
            ops.append(dict(q0=lst(theta), u0=lst(u0), a=lst(A), b=lst(B)))
        out = dict(
            robot=robot,
            urdf=rel,
            pinocchio=pin.__version__,
            coulomb_smoothing=EPS,
            gravity=lst(model.gravity.linear),
            joints=[j["name"] for j in info],
            continuous=[j["nq"] == 2 for j in info],
            damping=lst(model.damping),
            friction=lst(model.friction),
            states=states,
            operating_points=ops,
        )
        with open(os.path.join(HERE, robot + ".json"), "w") as f:
            json.dump(out, f, indent=None, separators=(",", ":"))
            f.write("\n")
        print(robot, "nv =", nv, "joints:", out["joints"][:4], "...")


if __name__ == "__main__":
    main()
