//! Spatial algebra (Featherstone, *Rigid Body Dynamics Algorithms*, 2008, ch. 2), in the
//! convention Pinocchio uses: a motion is `(linear, angular)`, a force `(force, torque)`, both
//! expressed in a body frame; a placement `M = (R, p)` maps coordinates of a child frame to its
//! parent (`x_parent = R x_child + p`).

use std::ops::{Add, AddAssign, Mul, Sub};

use nalgebra::{Matrix3, Vector3};

use super::Real;

/// `[v]x`: the matrix of the cross product `v x .`.
#[inline]
pub fn skew<T: Real>(v: &Vector3<T>) -> Matrix3<T> {
    let z = T::zero();
    Matrix3::new(z, -v.z, v.y, v.z, z, -v.x, -v.y, v.x, z)
}

/// A spatial motion (velocity or acceleration): linear and angular parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion<T: Real> {
    /// Linear part (velocity of the point at the frame origin).
    pub lin: Vector3<T>,
    /// Angular part.
    pub ang: Vector3<T>,
}

/// A spatial force: force and torque about the frame origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Force<T: Real> {
    /// Linear part (force).
    pub lin: Vector3<T>,
    /// Angular part (torque about the frame origin).
    pub ang: Vector3<T>,
}

impl<T: Real> Motion<T> {
    /// The zero motion.
    #[inline]
    pub fn zero() -> Self {
        Motion {
            lin: Vector3::zeros(),
            ang: Vector3::zeros(),
        }
    }

    /// From linear and angular parts.
    #[inline]
    pub fn new(lin: Vector3<T>, ang: Vector3<T>) -> Self {
        Motion { lin, ang }
    }

    /// Motion cross product `self x m` (Featherstone's `crm(v) m`).
    #[inline]
    pub fn cross_motion(&self, m: &Motion<T>) -> Motion<T> {
        Motion {
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
            ang: self.ang.cross(&m.ang),
        }
    }

    /// Force cross product `self x* f` (Featherstone's `crf(v) f`).
    #[inline]
    pub fn cross_force(&self, f: &Force<T>) -> Force<T> {
        Force {
            lin: self.ang.cross(&f.lin),
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
        }
    }

    /// `self` times a scalar.
    #[inline]
    pub fn scale(&self, s: T) -> Motion<T> {
        Motion {
            lin: self.lin * s,
            ang: self.ang * s,
        }
    }

    /// The pairing `f . m` (power).
    #[inline]
    pub fn dot_force(&self, f: &Force<T>) -> T {
        self.lin.dot(&f.lin) + self.ang.dot(&f.ang)
    }
}

impl<T: Real> Force<T> {
    /// The zero force.
    #[inline]
    pub fn zero() -> Self {
        Force {
            lin: Vector3::zeros(),
            ang: Vector3::zeros(),
        }
    }

    /// From force and torque.
    #[inline]
    pub fn new(lin: Vector3<T>, ang: Vector3<T>) -> Self {
        Force { lin, ang }
    }
}

impl<T: Real> Add for Motion<T> {
    type Output = Motion<T>;
    #[inline]
    fn add(self, o: Motion<T>) -> Motion<T> {
        Motion {
            lin: self.lin + o.lin,
            ang: self.ang + o.ang,
        }
    }
}

impl<T: Real> AddAssign for Motion<T> {
    #[inline]
    fn add_assign(&mut self, o: Motion<T>) {
        self.lin += o.lin;
        self.ang += o.ang;
    }
}

impl<T: Real> Add for Force<T> {
    type Output = Force<T>;
    #[inline]
    fn add(self, o: Force<T>) -> Force<T> {
        Force {
            lin: self.lin + o.lin,
            ang: self.ang + o.ang,
        }
    }
}

impl<T: Real> Sub for Force<T> {
    type Output = Force<T>;
    #[inline]
    fn sub(self, o: Force<T>) -> Force<T> {
        Force {
            lin: self.lin - o.lin,
            ang: self.ang - o.ang,
        }
    }
}

impl<T: Real> AddAssign for Force<T> {
    #[inline]
    fn add_assign(&mut self, o: Force<T>) {
        self.lin += o.lin;
        self.ang += o.ang;
    }
}

/// A rigid placement `(R, p)`: rotation and translation of a child frame in its parent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3<T: Real> {
    /// Rotation (child axes in parent coordinates).
    pub rot: Matrix3<T>,
    /// Position of the child origin in the parent frame.
    pub trans: Vector3<T>,
}

impl<T: Real> Se3<T> {
    /// The identity placement.
    #[inline]
    pub fn identity() -> Self {
        Se3 {
            rot: Matrix3::identity(),
            trans: Vector3::zeros(),
        }
    }

    /// From a rotation and a translation.
    #[inline]
    pub fn new(rot: Matrix3<T>, trans: Vector3<T>) -> Self {
        Se3 { rot, trans }
    }

    /// The inverse placement `(R^T, -R^T p)`.
    #[inline]
    pub fn inverse(&self) -> Se3<T> {
        let rt = self.rot.transpose();
        Se3 {
            trans: -(rt * self.trans),
            rot: rt,
        }
    }

    /// A motion given in the child frame, expressed in the parent frame.
    #[inline]
    pub fn act_motion(&self, m: &Motion<T>) -> Motion<T> {
        let ang = self.rot * m.ang;
        Motion {
            lin: self.rot * m.lin + self.trans.cross(&ang),
            ang,
        }
    }

    /// A motion given in the parent frame, expressed in the child frame.
    #[inline]
    pub fn act_inv_motion(&self, m: &Motion<T>) -> Motion<T> {
        Motion {
            lin: self.rot.tr_mul(&(m.lin - self.trans.cross(&m.ang))),
            ang: self.rot.tr_mul(&m.ang),
        }
    }

    /// A force given in the child frame, expressed in the parent frame.
    #[inline]
    pub fn act_force(&self, f: &Force<T>) -> Force<T> {
        let lin = self.rot * f.lin;
        Force {
            ang: self.rot * f.ang + self.trans.cross(&lin),
            lin,
        }
    }

    /// A rigid inertia given in the child frame, expressed in the parent frame.
    #[inline]
    pub fn act_inertia(&self, i: &RigidInertia<T>) -> RigidInertia<T> {
        // h' = R h + m p;  I_o' = R I_o R^T - [y][p] - [p][y] - m [p]^2 with y = R h.
        let y = self.rot * i.h;
        let p = skew(&self.trans);
        let yx = skew(&y);
        RigidInertia {
            mass: i.mass,
            h: y + self.trans * i.mass,
            i_o: self.rot * i.i_o * self.rot.transpose() - yx * p - p * yx - p * p * i.mass,
        }
    }

    /// The placement with `f64` entries converted to `T`.
    #[inline]
    pub fn lift(m: &Se3<f64>) -> Se3<T> {
        Se3 {
            rot: m.rot.map(T::from_f64),
            trans: m.trans.map(T::from_f64),
        }
    }
}

impl Se3<f64> {
    /// From URDF-style roll-pitch-yaw angles (fixed axes x, y, z: `R = Rz(yaw) Ry(pitch)
    /// Rx(roll)`) and a translation.
    pub fn from_rpy_xyz(rpy: [f64; 3], xyz: [f64; 3]) -> Self {
        Se3 {
            rot: rpy_matrix(rpy),
            trans: Vector3::from(xyz),
        }
    }
}

/// `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rpy_matrix([r, p, y]: [f64; 3]) -> Matrix3<f64> {
    let (sr, cr) = r.sin_cos();
    let (sp, cp) = p.sin_cos();
    let (sy, cy) = y.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

impl<T: Real> Mul for Se3<T> {
    type Output = Se3<T>;
    /// Composition: `(self * o)` maps `o`'s child frame into `self`'s parent frame.
    #[inline]
    fn mul(self, o: Se3<T>) -> Se3<T> {
        Se3 {
            rot: self.rot * o.rot,
            trans: self.trans + self.rot * o.trans,
        }
    }
}

/// The spatial inertia of a rigid body about a frame origin: mass `m`, first moment `h = m c`
/// (`c` the centre of mass) and rotational inertia `I_o` about the origin. This form adds and
/// transforms without dividing by the mass, so massless bodies need no special case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidInertia<T: Real> {
    /// Mass.
    pub mass: T,
    /// First moment of mass `m c`.
    pub h: Vector3<T>,
    /// Rotational inertia about the frame origin.
    pub i_o: Matrix3<T>,
}

impl<T: Real> RigidInertia<T> {
    /// No mass.
    #[inline]
    pub fn zero() -> Self {
        RigidInertia {
            mass: T::zero(),
            h: Vector3::zeros(),
            i_o: Matrix3::zeros(),
        }
    }

    /// Force = inertia x motion: `f = m v - h x w`, `n = I_o w + h x v`.
    #[inline]
    pub fn mul_motion(&self, m: &Motion<T>) -> Force<T> {
        Force {
            lin: m.lin * self.mass - self.h.cross(&m.ang),
            ang: self.i_o * m.ang + self.h.cross(&m.lin),
        }
    }

    /// The inertia with `f64` entries converted to `T`.
    #[inline]
    pub fn lift(i: &RigidInertia<f64>) -> RigidInertia<T> {
        RigidInertia {
            mass: T::from_f64(i.mass),
            h: i.h.map(T::from_f64),
            i_o: i.i_o.map(T::from_f64),
        }
    }
}

impl RigidInertia<f64> {
    /// From mass, centre of mass `c` and rotational inertia `I_c` about the centre of mass,
    /// all in the body frame: `I_o = I_c - m [c]x^2` (parallel axes).
    pub fn from_com(mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> Self {
        let cx = skew(&com);
        RigidInertia {
            mass,
            h: com * mass,
            i_o: inertia_com - cx * cx * mass,
        }
    }
}

impl<T: Real> Add for RigidInertia<T> {
    type Output = RigidInertia<T>;
    #[inline]
    fn add(self, o: RigidInertia<T>) -> RigidInertia<T> {
        RigidInertia {
            mass: self.mass + o.mass,
            h: self.h + o.h,
            i_o: self.i_o + o.i_o,
        }
    }
}

impl<T: Real> AddAssign for RigidInertia<T> {
    #[inline]
    fn add_assign(&mut self, o: RigidInertia<T>) {
        *self = *self + o;
    }
}

/// An articulated-body inertia: a symmetric 6x6 operator from motions to forces, stored as
/// 3x3 blocks `[[A, B], [B^T, C]]` in `(linear, angular)` order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArticulatedInertia {
    /// Linear-linear block (symmetric).
    pub a: Matrix3<f64>,
    /// Linear-angular block.
    pub b: Matrix3<f64>,
    /// Angular-angular block (symmetric).
    pub c: Matrix3<f64>,
}

impl ArticulatedInertia {
    /// The 6x6 operator of a rigid inertia: `A = m 1`, `B = -[h]x`, `C = I_o`.
    #[inline]
    pub fn from_rigid(i: &RigidInertia<f64>) -> Self {
        ArticulatedInertia {
            a: Matrix3::from_diagonal_element(i.mass),
            b: -skew(&i.h),
            c: i.i_o,
        }
    }

    /// `self * m`.
    #[inline]
    pub fn mul_motion(&self, m: &Motion<f64>) -> Force<f64> {
        Force {
            lin: self.a * m.lin + self.b * m.ang,
            ang: self.b.tr_mul(&m.lin) + self.c * m.ang,
        }
    }

    /// `self -= u u^T / d` for a force-valued column `u`.
    #[inline]
    pub fn sub_rank1(&mut self, u: &Force<f64>, d_inv: f64) {
        let ul = u.lin * d_inv;
        let ua = u.ang * d_inv;
        self.a -= ul * u.lin.transpose();
        self.b -= ul * u.ang.transpose();
        self.c -= ua * u.ang.transpose();
    }

    /// `self += m.act(i)`: `i` given in a child frame with placement `m`, added in the parent.
    #[inline]
    pub fn add_acted(&mut self, m: &Se3<f64>, i: &ArticulatedInertia) {
        // Rotate, then translate: with P = [p]x, A' = A, B' = B - A P,
        // C' = C + P B - B^T P - P A P (X_f I X_m^-1 in blocks; (P B)^T = -B^T P).
        let r = &m.rot;
        let a = r * i.a * r.transpose();
        let b = r * i.b * r.transpose();
        let c = r * i.c * r.transpose();
        let p = skew(&m.trans);
        let ap = a * p;
        let pb = p * b;
        self.a += a;
        self.b += b - ap;
        self.c += c + pb + pb.transpose() - p * ap;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn placement() -> Se3<f64> {
        Se3::from_rpy_xyz([0.3, -0.7, 1.1], [0.2, -0.5, 0.9])
    }

    fn inertia() -> RigidInertia<f64> {
        let ic = Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.25);
        RigidInertia::from_com(2.5, Vector3::new(0.1, -0.2, 0.3), ic)
    }

    #[test]
    fn acted_inertia_maps_acted_motions_to_acted_forces() {
        let m = placement();
        let i = inertia();
        let v = Motion::new(Vector3::new(0.4, -1.0, 0.2), Vector3::new(0.7, 0.1, -0.3));
        let f_child = i.mul_motion(&v);
        let f_parent = m.act_inertia(&i).mul_motion(&m.act_motion(&v));
        assert!((m.act_force(&f_child).lin - f_parent.lin).norm() < 1e-13);
        assert!((m.act_force(&f_child).ang - f_parent.ang).norm() < 1e-13);
        let mut ai = ArticulatedInertia {
            a: Matrix3::zeros(),
            b: Matrix3::zeros(),
            c: Matrix3::zeros(),
        };
        ai.add_acted(&m, &ArticulatedInertia::from_rigid(&i));
        let g = ai.mul_motion(&m.act_motion(&v));
        assert!((g.lin - f_parent.lin).norm() < 1e-13);
        assert!((g.ang - f_parent.ang).norm() < 1e-13);
    }

    #[test]
    fn act_inv_undoes_act_and_power_is_invariant() {
        let m = placement();
        let v = Motion::new(Vector3::new(0.4, -1.0, 0.2), Vector3::new(0.7, 0.1, -0.3));
        let back = m.act_inv_motion(&m.act_motion(&v));
        assert!((back.lin - v.lin).norm() < 1e-14 && (back.ang - v.ang).norm() < 1e-14);
        let f = inertia().mul_motion(&v);
        let p0 = v.dot_force(&f);
        let p1 = m.act_motion(&v).dot_force(&m.act_force(&f));
        assert!((p0 - p1).abs() < 1e-13);
        let mi = m * m.inverse();
        assert!((mi.rot - Matrix3::identity()).norm() < 1e-14 && mi.trans.norm() < 1e-14);
    }

    #[test]
    fn rpy_is_z_y_x_fixed_axes() {
        let r = rpy_matrix([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let x = r * Vector3::x();
        assert!((x - Vector3::y()).norm() < 1e-15);
        let r = rpy_matrix([0.2, 0.3, 0.4]);
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
    }
}
