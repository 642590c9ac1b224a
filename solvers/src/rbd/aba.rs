//! Articulated-body algorithm: forward dynamics `qdd = M(q)^-1 (tau - C(q, v) v - g(q))` in
//! O(n) (Featherstone 2008, table 7.1), without allocation.

use super::rnea::{base_acceleration, check_len};
use super::{ArticulatedInertia, Model, Motion, Workspace};

/// Rigid-body forward dynamics: accelerations `qdd` under joint forces `tau` (no passive
/// friction: as Pinocchio's `aba`). Panics if a slice's length is not `model.nv()`.
pub fn aba(
    model: &Model,
    ws: &mut Workspace<f64>,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
) {
    let n = model.nv();
    for (what, len) in [
        ("q", q.len()),
        ("v", v.len()),
        ("tau", tau.len()),
        ("qdd", qdd.len()),
    ] {
        check_len(what, n, len);
    }
    ws.ensure(n);
    let joints = model.joints();
    // Pass 1: velocities, bias accelerations and bias forces.
    for (i, joint) in joints.iter().enumerate() {
        let m = joint.local_placement(q[i]);
        let vj = joint.subspace::<f64>().scale(v[i]);
        let vi = match joint.parent {
            None => vj,
            Some(p) => m.act_inv_motion(&ws.v[p]) + vj,
        };
        let inertia = &model.inertias()[i];
        ws.c[i] = vi.cross_motion(&vj);
        ws.ia[i] = ArticulatedInertia::from_rigid(inertia);
        ws.f[i] = vi.cross_force(&inertia.mul_motion(&vi));
        ws.li_m_i[i] = m;
        ws.v[i] = vi;
    }
    // Pass 2: articulated inertias and bias forces, leaves to root.
    for i in (0..n).rev() {
        let joint = &joints[i];
        let s = joint.subspace::<f64>();
        let u_col = ws.ia[i].mul_motion(&s);
        let d_inv = 1.0 / s.dot_force(&u_col);
        let u = tau[i] - s.dot_force(&ws.f[i]);
        ws.u_col[i] = u_col;
        ws.d_inv[i] = d_inv;
        ws.u[i] = u;
        if let Some(p) = joint.parent {
            let mut ia = ws.ia[i];
            ia.sub_rank1(&u_col, d_inv);
            let ud = u * d_inv;
            let mut pa = ws.f[i] + ia.mul_motion(&ws.c[i]);
            pa.lin += u_col.lin * ud;
            pa.ang += u_col.ang * ud;
            let m = ws.li_m_i[i];
            ws.ia[p].add_acted(&m, &ia);
            let fp = m.act_force(&pa);
            ws.f[p] += fp;
        }
    }
    // Pass 3: accelerations, root to leaves.
    let a0: Motion<f64> = base_acceleration(model);
    for (i, joint) in joints.iter().enumerate() {
        let ap = match joint.parent {
            None => a0,
            Some(p) => ws.a[p],
        };
        let mut ai = ws.li_m_i[i].act_inv_motion(&ap) + ws.c[i];
        let qi = (ws.u[i] - ai.dot_force(&ws.u_col[i])) * ws.d_inv[i];
        ai += joint.subspace::<f64>().scale(qi);
        qdd[i] = qi;
        ws.a[i] = ai;
    }
}

/// Forward dynamics with the model's passive joint friction:
/// `qdd = aba(q, v, tau + passive(v))`. Panics if a slice's length is not `model.nv()`.
pub fn forward_dynamics(
    model: &Model,
    ws: &mut Workspace<f64>,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
) {
    let n = model.nv();
    check_len("tau", n, tau.len());
    check_len("v", n, v.len());
    ws.ensure(n);
    let mut total = std::mem::take(&mut ws.tau);
    model.passive_torque(v, &mut total[..n]);
    for (t, &ti) in total.iter_mut().zip(tau) {
        *t += ti;
    }
    aba(model, ws, q, v, &total[..n], qdd);
    ws.tau = total;
}
