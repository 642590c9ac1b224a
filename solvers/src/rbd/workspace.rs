//! Preallocated per-body buffers shared by the algorithms, so that the simulation hot path does
//! not allocate.

use nalgebra::Matrix3;

use super::{ArticulatedInertia, Force, Motion, Real, RigidInertia, Se3};

/// Scratch space for [`rnea`](super::rnea), [`crba`](super::crba), [`aba`](super::aba) and
/// friends. Build it once per model ([`Workspace::new`]) and reuse it: the algorithms only
/// grow it (once) if it is smaller than the model they are given.
#[derive(Debug, Clone, Default)]
pub struct Workspace<T: Real = f64> {
    pub(crate) li_m_i: Vec<Se3<T>>,
    pub(crate) v: Vec<Motion<T>>,
    pub(crate) a: Vec<Motion<T>>,
    pub(crate) c: Vec<Motion<T>>,
    pub(crate) f: Vec<Force<T>>,
    pub(crate) ic: Vec<RigidInertia<T>>,
    pub(crate) ia: Vec<ArticulatedInertia>,
    pub(crate) u_col: Vec<Force<f64>>,
    pub(crate) d_inv: Vec<f64>,
    pub(crate) u: Vec<f64>,
    pub(crate) tau: Vec<f64>,
}

impl<T: Real> Workspace<T> {
    /// Buffers for a model with `nv` degrees of freedom.
    pub fn new(nv: usize) -> Self {
        let mut w = Workspace {
            li_m_i: Vec::new(),
            v: Vec::new(),
            a: Vec::new(),
            c: Vec::new(),
            f: Vec::new(),
            ic: Vec::new(),
            ia: Vec::new(),
            u_col: Vec::new(),
            d_inv: Vec::new(),
            u: Vec::new(),
            tau: Vec::new(),
        };
        w.ensure(nv);
        w
    }

    /// Number of bodies the buffers hold.
    pub fn capacity(&self) -> usize {
        self.v.len()
    }

    /// Grows the buffers to hold `nv` bodies (never shrinks; allocates only when growing).
    #[inline]
    pub fn ensure(&mut self, nv: usize) {
        if self.v.len() >= nv {
            return;
        }
        let z3 = Matrix3::zeros();
        self.li_m_i.resize(nv, Se3::identity());
        self.v.resize(nv, Motion::zero());
        self.a.resize(nv, Motion::zero());
        self.c.resize(nv, Motion::zero());
        self.f.resize(nv, Force::zero());
        self.ic.resize(nv, RigidInertia::zero());
        self.ia.resize(
            nv,
            ArticulatedInertia {
                a: z3,
                b: z3,
                c: z3,
            },
        );
        self.u_col.resize(nv, Force::zero());
        self.d_inv.resize(nv, 0.0);
        self.u.resize(nv, 0.0);
        self.tau.resize(nv, 0.0);
    }
}
