//! Mechanical energy: kinetic `sum_i 1/2 v_i . I_i v_i` (= `1/2 v^T M v`) and gravitational
//! potential `-g . sum_i m_i c_i` (centres of mass in the base frame, zero at the base origin).

use super::rnea::check_len;
use super::{Model, Motion, Se3, Workspace};

/// Kinetic energy at `(q, v)`. Panics if a slice's length is not `model.nv()`.
pub fn kinetic_energy(model: &Model, ws: &mut Workspace<f64>, q: &[f64], v: &[f64]) -> f64 {
    let n = model.nv();
    check_len("q", n, q.len());
    check_len("v", n, v.len());
    ws.ensure(n);
    let mut e = 0.0;
    for (i, joint) in model.joints().iter().enumerate() {
        let m = joint.local_placement(q[i]);
        let vp = joint.parent.map_or(Motion::zero(), |p| ws.v[p]);
        let vi = m.act_inv_motion(&vp) + joint.subspace::<f64>().scale(v[i]);
        e += 0.5 * vi.dot_force(&model.inertias()[i].mul_motion(&vi));
        ws.v[i] = vi;
    }
    e
}

/// Gravitational potential energy at `q`. Panics if `q.len() != model.nv()`.
pub fn potential_energy(model: &Model, ws: &mut Workspace<f64>, q: &[f64]) -> f64 {
    let n = model.nv();
    check_len("q", n, q.len());
    ws.ensure(n);
    let g = model.gravity();
    let mut e = 0.0;
    for (i, joint) in model.joints().iter().enumerate() {
        let local = joint.local_placement(q[i]);
        let world: Se3<f64> = match joint.parent {
            None => local,
            Some(p) => ws.li_m_i[p] * local,
        };
        let inertia = world.act_inertia(&model.inertias()[i]);
        e -= g.dot(&inertia.h);
        // ws.li_m_i holds world placements here.
        ws.li_m_i[i] = world;
    }
    e
}
