//! Composite-rigid-body algorithm: the joint-space mass matrix `M(q)` (Featherstone 2008,
//! table 6.2), exploiting the tree's branch-induced sparsity.

use nalgebra::DMatrix;

use super::rnea::check_len;
use super::{Model, Workspace};

/// Writes the symmetric mass matrix `M(q)` (`nv x nv`, both triangles) into `m`.
/// Panics if `q.len()` or `m`'s shape does not match `model.nv()`.
pub fn crba(model: &Model, ws: &mut Workspace<f64>, q: &[f64], m: &mut DMatrix<f64>) {
    let n = model.nv();
    check_len("q", n, q.len());
    assert!(m.nrows() == n && m.ncols() == n, "rbd: M must be {n}x{n}");
    ws.ensure(n);
    let joints = model.joints();
    for (i, joint) in joints.iter().enumerate() {
        ws.li_m_i[i] = joint.local_placement(q[i]);
        ws.ic[i] = model.inertias()[i];
    }
    m.fill(0.0);
    for i in (0..n).rev() {
        let s = joints[i].subspace::<f64>();
        let mut f = ws.ic[i].mul_motion(&s);
        m[(i, i)] = s.dot_force(&f);
        let mut j = i;
        while let Some(p) = joints[j].parent {
            f = ws.li_m_i[j].act_force(&f);
            j = p;
            let mij = joints[j].subspace::<f64>().dot_force(&f);
            m[(i, j)] = mij;
            m[(j, i)] = mij;
        }
        if let Some(p) = joints[i].parent {
            let acted = ws.li_m_i[i].act_inertia(&ws.ic[i]);
            ws.ic[p] += acted;
        }
    }
}
