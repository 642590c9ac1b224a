//! Block upper-triangular matrices `[[A11, A12], [0, A22]]` as an algebra of their own, for the
//! scaling-and-squaring Pade exponential and its Frechet derivative ([`super::expm_frechet`]).
//!
//! Van Loan's block `[[-M^T, W], [0, M]] h` ([`super::interval_cost`]) and its parameter
//! directions have this shape, and so does every power, Pade part and squaring formed from them:
//! a product takes four products of the blocks instead of the eight of the dense `2p` product,
//! and the Pade denominator's factorisation two factorisations of size `p` (each an eighth of one
//! of size `2p`). The result is the exponential of the dense block to rounding.

use faer::linalg::solvers::Solve;
use nalgebra::DMatrix;

/// What the Pade exponential and its Frechet derivative need of a matrix type: the ring
/// operations, the 1-norm and a factorisation of the Pade denominator.
pub(crate) trait PadeMatrix: Clone {
    /// Its factorisation.
    type Factor;
    /// Its size (rows).
    fn size(&self) -> usize;
    /// The identity of its shape.
    fn identity_like(&self) -> Self;
    /// `self * o`.
    fn mul(&self, o: &Self) -> Self;
    /// `self * s`.
    fn scaled(&self, s: f64) -> Self;
    /// `self + o`.
    fn plus(self, o: &Self) -> Self;
    /// `self - o`.
    fn minus(&self, o: &Self) -> Self;
    /// The largest absolute column sum.
    fn norm1(&self) -> f64;
    /// Whether every entry is finite.
    fn finite(&self) -> bool;
    /// The LU factors of `self`.
    fn factor(self) -> Self::Factor;
    /// `self^{-1} rhs` from its factors, `None` when singular or not finite.
    fn solve(f: &Self::Factor, rhs: &Self) -> Option<Self>;
}

/// Dimension from which a dense factorisation is faer's blocked LU.
const FAER_MIN_DIM: usize = 64;

/// The LU factors of a dense matrix.
pub(crate) enum DenseFactor {
    Small(nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>),
    Large(faer::linalg::solvers::PartialPivLu<f64>),
}

impl DenseFactor {
    fn new(q: DMatrix<f64>) -> Self {
        if q.nrows() >= FAER_MIN_DIM {
            let f = faer::MatRef::from_column_major_slice(q.as_slice(), q.nrows(), q.ncols());
            DenseFactor::Large(f.partial_piv_lu())
        } else {
            DenseFactor::Small(q.lu())
        }
    }

    fn solve(&self, rhs: &DMatrix<f64>) -> Option<DMatrix<f64>> {
        let x = match self {
            DenseFactor::Small(lu) => lu.solve(rhs)?,
            DenseFactor::Large(lu) => {
                let r =
                    faer::MatRef::from_column_major_slice(rhs.as_slice(), rhs.nrows(), rhs.ncols());
                let s = lu.solve(r);
                DMatrix::from_fn(s.nrows(), s.ncols(), |i, j| s[(i, j)])
            }
        };
        x.iter().all(|v| v.is_finite()).then_some(x)
    }
}

fn norm1(a: &DMatrix<f64>) -> f64 {
    a.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

impl PadeMatrix for DMatrix<f64> {
    type Factor = DenseFactor;

    fn size(&self) -> usize {
        self.nrows()
    }

    fn identity_like(&self) -> Self {
        DMatrix::identity(self.nrows(), self.ncols())
    }

    fn mul(&self, o: &Self) -> Self {
        self * o
    }

    fn scaled(&self, s: f64) -> Self {
        self * s
    }

    fn plus(self, o: &Self) -> Self {
        self + o
    }

    fn minus(&self, o: &Self) -> Self {
        self - o
    }

    fn norm1(&self) -> f64 {
        norm1(self)
    }

    fn finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }

    fn factor(self) -> DenseFactor {
        DenseFactor::new(self)
    }

    fn solve(f: &DenseFactor, rhs: &Self) -> Option<Self> {
        f.solve(rhs)
    }
}

/// A block upper-triangular matrix `[[a11, a12], [0, a22]]` with square diagonal blocks of one
/// size.
#[derive(Debug, Clone, PartialEq)]
pub struct UpperBlock {
    /// The upper-left block.
    pub a11: DMatrix<f64>,
    /// The upper-right block.
    pub a12: DMatrix<f64>,
    /// The lower-right block.
    pub a22: DMatrix<f64>,
}

impl UpperBlock {
    /// The dense matrix (for checks).
    pub fn dense(&self) -> DMatrix<f64> {
        let p = self.a11.nrows();
        let mut m = DMatrix::zeros(2 * p, 2 * p);
        m.view_mut((0, 0), (p, p)).copy_from(&self.a11);
        m.view_mut((0, p), (p, p)).copy_from(&self.a12);
        m.view_mut((p, p), (p, p)).copy_from(&self.a22);
        m
    }

    /// Whether the three blocks are square and of one size.
    pub fn well_shaped(&self) -> bool {
        let p = self.a11.nrows();
        [&self.a11, &self.a12, &self.a22]
            .iter()
            .all(|b| b.shape() == (p, p))
    }
}

/// The factors of a block upper-triangular matrix: its diagonal blocks' and its upper-right
/// block (for the back substitution).
pub(crate) struct UpperFactor {
    f11: DenseFactor,
    a12: DMatrix<f64>,
    f22: DenseFactor,
}

impl PadeMatrix for UpperBlock {
    type Factor = UpperFactor;

    fn size(&self) -> usize {
        2 * self.a11.nrows()
    }

    fn identity_like(&self) -> Self {
        let p = self.a11.nrows();
        UpperBlock {
            a11: DMatrix::identity(p, p),
            a12: DMatrix::zeros(p, p),
            a22: DMatrix::identity(p, p),
        }
    }

    fn mul(&self, o: &Self) -> Self {
        UpperBlock {
            a11: &self.a11 * &o.a11,
            a12: &self.a11 * &o.a12 + &self.a12 * &o.a22,
            a22: &self.a22 * &o.a22,
        }
    }

    fn scaled(&self, s: f64) -> Self {
        UpperBlock {
            a11: &self.a11 * s,
            a12: &self.a12 * s,
            a22: &self.a22 * s,
        }
    }

    fn plus(self, o: &Self) -> Self {
        UpperBlock {
            a11: self.a11 + &o.a11,
            a12: self.a12 + &o.a12,
            a22: self.a22 + &o.a22,
        }
    }

    fn minus(&self, o: &Self) -> Self {
        UpperBlock {
            a11: &self.a11 - &o.a11,
            a12: &self.a12 - &o.a12,
            a22: &self.a22 - &o.a22,
        }
    }

    fn norm1(&self) -> f64 {
        // the left columns hold a11 only; the right ones a12 over a22
        let left = norm1(&self.a11);
        let right = self
            .a12
            .column_iter()
            .zip(self.a22.column_iter())
            .map(|(u, l)| u.iter().chain(l.iter()).map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        left.max(right)
    }

    fn finite(&self) -> bool {
        [&self.a11, &self.a12, &self.a22]
            .iter()
            .all(|b| b.iter().all(|v| v.is_finite()))
    }

    fn factor(self) -> UpperFactor {
        UpperFactor {
            f11: DenseFactor::new(self.a11),
            a12: self.a12,
            f22: DenseFactor::new(self.a22),
        }
    }

    fn solve(f: &UpperFactor, rhs: &Self) -> Option<Self> {
        // [[Q11, Q12], [0, Q22]] X = R by back substitution on the blocks
        let x22 = f.f22.solve(&rhs.a22)?;
        let x12 = f.f11.solve(&(&rhs.a12 - &f.a12 * &x22))?;
        let x11 = f.f11.solve(&rhs.a11)?;
        Some(UpperBlock {
            a11: x11,
            a12: x12,
            a22: x22,
        })
    }
}

/// Several block upper-triangular matrices `[[a11, a12_i], [0, a22]]` that share their
/// diagonal blocks (Van Loan blocks of one generator and several weights): their Pade parts and
/// squarings share the diagonal blocks' products, and each further upper-right block adds two
/// products of size `p` to each product (instead of four). Block by block the arithmetic is
/// that of [`UpperBlock`]; the degree and scaling are chosen for the largest of the matrices.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SharedUpper {
    pub(crate) a11: DMatrix<f64>,
    pub(crate) a12: Vec<DMatrix<f64>>,
    pub(crate) a22: DMatrix<f64>,
}

/// The factors of a [`SharedUpper`]: its diagonal blocks' and its upper-right blocks.
pub(crate) struct SharedFactor {
    f11: DenseFactor,
    a12: Vec<DMatrix<f64>>,
    f22: DenseFactor,
}

impl PadeMatrix for SharedUpper {
    type Factor = SharedFactor;

    fn size(&self) -> usize {
        2 * self.a11.nrows()
    }

    fn identity_like(&self) -> Self {
        let p = self.a11.nrows();
        SharedUpper {
            a11: DMatrix::identity(p, p),
            a12: vec![DMatrix::zeros(p, p); self.a12.len()],
            a22: DMatrix::identity(p, p),
        }
    }

    fn mul(&self, o: &Self) -> Self {
        SharedUpper {
            a11: &self.a11 * &o.a11,
            a12: self
                .a12
                .iter()
                .zip(&o.a12)
                .map(|(s12, o12)| &self.a11 * o12 + s12 * &o.a22)
                .collect(),
            a22: &self.a22 * &o.a22,
        }
    }

    fn scaled(&self, s: f64) -> Self {
        SharedUpper {
            a11: &self.a11 * s,
            a12: self.a12.iter().map(|b| b * s).collect(),
            a22: &self.a22 * s,
        }
    }

    fn plus(self, o: &Self) -> Self {
        SharedUpper {
            a11: self.a11 + &o.a11,
            a12: self
                .a12
                .into_iter()
                .zip(&o.a12)
                .map(|(b, c)| b + c)
                .collect(),
            a22: self.a22 + &o.a22,
        }
    }

    fn minus(&self, o: &Self) -> Self {
        SharedUpper {
            a11: &self.a11 - &o.a11,
            a12: self.a12.iter().zip(&o.a12).map(|(b, c)| b - c).collect(),
            a22: &self.a22 - &o.a22,
        }
    }

    fn norm1(&self) -> f64 {
        // the largest of the matrices' norms ([`UpperBlock::norm1`] of each)
        let left = norm1(&self.a11);
        let right = self
            .a12
            .iter()
            .map(|a12| {
                a12.column_iter()
                    .zip(self.a22.column_iter())
                    .map(|(u, l)| u.iter().chain(l.iter()).map(|v| v.abs()).sum::<f64>())
                    .fold(0.0, f64::max)
            })
            .fold(norm1(&self.a22), f64::max);
        left.max(right)
    }

    fn finite(&self) -> bool {
        std::iter::once(&self.a11)
            .chain(&self.a12)
            .chain(std::iter::once(&self.a22))
            .all(|b| b.iter().all(|v| v.is_finite()))
    }

    fn factor(self) -> SharedFactor {
        SharedFactor {
            f11: DenseFactor::new(self.a11),
            a12: self.a12,
            f22: DenseFactor::new(self.a22),
        }
    }

    fn solve(f: &SharedFactor, rhs: &Self) -> Option<Self> {
        // as [`UpperBlock`]'s back substitution, once per upper-right block
        let x22 = f.f22.solve(&rhs.a22)?;
        let mut a12 = Vec::with_capacity(rhs.a12.len());
        for (r12, f12) in rhs.a12.iter().zip(&f.a12) {
            a12.push(f.f11.solve(&(r12 - f12 * &x22))?);
        }
        let x11 = f.f11.solve(&rhs.a11)?;
        Some(SharedUpper {
            a11: x11,
            a12,
            a22: x22,
        })
    }
}
