"""Reference for codesign/tests/urdf_payload.rs: the UR5 carrying a payload (a point mass at a
point of the `tool0` link frame), computed with Pinocchio 4.1 (no codesign code). Writes
payload_reference.json beside this script.

Run from the repository root (needs `pip install pin==4.1.0`; CI reads the committed JSON):

    python codesign/tests/data/pinocchio/make_payload_reference.py

The payload is added the way Pinocchio adds any body: `pin.Inertia(mass, com, 0)` in the
tool0 frame, moved into its parent joint's frame by the frame's placement (`placement.act`) and
summed into `model.inertias[parent]` (the parallel-axis theorem). At seeded random states
inside the joint limits it records q, v, a, rnea(q, v, a), the gravity torque g(q) and M(q),
with and without the payload.
"""

import json
import os

import numpy as np
import pinocchio as pin

URDF = "problems/robots/ur5/ur5_robot.urdf"
PAYLOADS = [
    {"link": "tool0", "mass": 3.0, "com": [0.0, 0.0, 0.05]},
    {"link": "tool0", "mass": 1.0, "com": [0.02, -0.03, 0.1]},
    {"link": "forearm_link", "mass": 0.5, "com": [0.1, 0.0, 0.02]},
]
N_STATES = 4


def with_payload(model, p):
    m = model.copy()
    fid = m.getFrameId(p["link"])
    frame = m.frames[fid]
    body = pin.Inertia(p["mass"], np.array(p["com"]), np.zeros((3, 3)))
    m.inertias[frame.parentJoint] = m.inertias[frame.parentJoint] + frame.placement.act(body)
    return m


def figures(model, q, v, a):
    data = model.createData()
    rnea = pin.rnea(model, data, q, v, a).copy()
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    mm = pin.crba(model, data, q).copy()
    mm = np.triu(mm) + np.triu(mm, 1).T
    return {"rnea": rnea.tolist(), "gravity_torque": g.tolist(), "mass_matrix": mm.tolist()}


def main():
    model = pin.buildModelFromUrdf(URDF)
    rng = np.random.default_rng(20261217)
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    states = []
    for _ in range(N_STATES):
        q = rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi))
        v = rng.uniform(-1.0, 1.0, model.nv)
        a = rng.uniform(-2.0, 2.0, model.nv)
        states.append({"q": q.tolist(), "v": v.tolist(), "a": a.tolist(),
                       "nominal": figures(model, q, v, a),
                       "payloads": [figures(with_payload(model, p), q, v, a) for p in PAYLOADS]})
    out = {"urdf": URDF, "pinocchio": pin.__version__,
           "joints": [model.names[i] for i in range(1, model.njoints)],
           "payloads": PAYLOADS, "states": states}
    path = os.path.join(os.path.dirname(__file__), "payload_reference.json")
    with open(path, "w") as f:
        json.dump(out, f, indent=1)
    print("wrote", path)


if __name__ == "__main__":
    main()
