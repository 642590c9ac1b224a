//! Recursive Newton-Euler algorithm: inverse dynamics `tau = M(q) a + C(q, v) v + g(q)`
//! (Featherstone 2008, table 5.1), generic over the scalar so that [`Dual`](super::Dual)
//! numbers differentiate it. Gravity enters as a fictitious base acceleration `-g`.
//! Passive joint friction is not part of inverse dynamics (as in Pinocchio).

use nalgebra::Vector3;

use super::{Force, Model, Motion, Real, RigidInertia, Workspace};

/// Checks slice lengths against the model (programmer errors: panics).
#[inline]
pub(crate) fn check_len(what: &str, n: usize, got: usize) {
    assert_eq!(
        got, n,
        "rbd: {what} has length {got}, the model has {n} DoFs"
    );
}

/// The base's spatial acceleration: `-g` (so gravity needs no separate term).
#[inline]
pub(crate) fn base_acceleration<T: Real>(model: &Model) -> Motion<T> {
    Motion::new(-model.gravity().map(T::from_f64), Vector3::zeros())
}

/// Inverse dynamics: the joint forces `tau` that give accelerations `a` at `(q, v)`, gravity
/// included. Panics if a slice's length is not `model.nv()`.
pub fn rnea<T: Real>(
    model: &Model,
    ws: &mut Workspace<T>,
    q: &[T],
    v: &[T],
    a: &[T],
    tau: &mut [T],
) {
    let n = model.nv();
    for (what, len) in [
        ("q", q.len()),
        ("v", v.len()),
        ("a", a.len()),
        ("tau", tau.len()),
    ] {
        check_len(what, n, len);
    }
    ws.ensure(n);
    let a0 = base_acceleration::<T>(model);
    for (i, joint) in model.joints().iter().enumerate() {
        let m = joint.local_placement(q[i]);
        let s = joint.subspace::<T>();
        let vj = s.scale(v[i]);
        let (vp, ap) = match joint.parent {
            None => (Motion::zero(), a0),
            Some(p) => (ws.v[p], ws.a[p]),
        };
        let vi = m.act_inv_motion(&vp) + vj;
        let ai = m.act_inv_motion(&ap) + s.scale(a[i]) + vi.cross_motion(&vj);
        let inertia = RigidInertia::<T>::lift(&model.inertias()[i]);
        ws.f[i] = inertia.mul_motion(&ai) + vi.cross_force(&inertia.mul_motion(&vi));
        ws.li_m_i[i] = m;
        ws.v[i] = vi;
        ws.a[i] = ai;
    }
    backward_project(model, ws, tau);
}

/// Backward pass shared by the Newton-Euler variants: `tau_i = S_i . f_i`, `f_parent += f_i`.
#[inline]
fn backward_project<T: Real>(model: &Model, ws: &mut Workspace<T>, tau: &mut [T]) {
    for (i, joint) in model.joints().iter().enumerate().rev() {
        tau[i] = joint.subspace::<T>().dot_force(&ws.f[i]);
        if let Some(p) = joint.parent {
            let fp: Force<T> = ws.li_m_i[i].act_force(&ws.f[i]);
            ws.f[p] += fp;
        }
    }
}

/// Generalised gravity `g(q) = rnea(q, 0, 0)`: the joint forces that hold the robot still at
/// `q`. Panics if a slice's length is not `model.nv()`.
pub fn gravity_torque<T: Real>(model: &Model, ws: &mut Workspace<T>, q: &[T], g: &mut [T]) {
    let n = model.nv();
    check_len("q", n, q.len());
    check_len("g", n, g.len());
    ws.ensure(n);
    let a0 = base_acceleration::<T>(model);
    for (i, joint) in model.joints().iter().enumerate() {
        let m = joint.local_placement(q[i]);
        let ap = match joint.parent {
            None => a0,
            Some(p) => ws.a[p],
        };
        let ai = m.act_inv_motion(&ap);
        ws.f[i] = RigidInertia::<T>::lift(&model.inertias()[i]).mul_motion(&ai);
        ws.li_m_i[i] = m;
        ws.a[i] = ai;
    }
    backward_project(model, ws, g);
}
