//! Two `f64` lanes: the even and the odd row of a pair in the kernels of [`super::varpro`],
//! kept apart as two independent sums. On x86-64 they are one SSE2 register (part of the
//! baseline instruction set; the intrinsics are called in `unsafe` blocks whose only
//! requirement, SSE2, holds at compile time); elsewhere two scalars. Either way every lane sees exactly the
//! scalar IEEE arithmetic (one rounding per operation, no fused multiply-add), so the results
//! do not depend on the platform's route.

// SAFETY (every `unsafe` block below): the intrinsics only need SSE2, which this module is
// compiled for (`target_feature = "sse2"`, part of the x86-64 baseline); none reads memory.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod imp {
    use std::arch::x86_64::{
        __m128d, _mm_add_pd, _mm_cvtsd_f64, _mm_mul_pd, _mm_set_pd, _mm_set1_pd, _mm_setzero_pd,
        _mm_unpackhi_pd,
    };

    /// Two lanes in one register.
    #[derive(Clone, Copy)]
    pub struct Lanes(__m128d);

    impl Lanes {
        #[inline(always)]
        pub fn new(lo: f64, hi: f64) -> Self {
            Lanes(unsafe { _mm_set_pd(hi, lo) })
        }
        #[inline(always)]
        pub fn splat(v: f64) -> Self {
            Lanes(unsafe { _mm_set1_pd(v) })
        }
        #[inline(always)]
        pub fn zero() -> Self {
            Lanes(unsafe { _mm_setzero_pd() })
        }
        #[inline(always)]
        pub fn mul(self, b: Self) -> Self {
            Lanes(unsafe { _mm_mul_pd(self.0, b.0) })
        }
        #[inline(always)]
        pub fn add(self, b: Self) -> Self {
            Lanes(unsafe { _mm_add_pd(self.0, b.0) })
        }
        #[inline(always)]
        pub fn lo(self) -> f64 {
            unsafe { _mm_cvtsd_f64(self.0) }
        }
        #[inline(always)]
        pub fn hi(self) -> f64 {
            unsafe { _mm_cvtsd_f64(_mm_unpackhi_pd(self.0, self.0)) }
        }
    }
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
mod imp {
    /// Two lanes as two scalars.
    #[derive(Clone, Copy)]
    pub struct Lanes([f64; 2]);

    impl Lanes {
        #[inline(always)]
        pub fn new(lo: f64, hi: f64) -> Self {
            Lanes([lo, hi])
        }
        #[inline(always)]
        pub fn splat(v: f64) -> Self {
            Lanes([v, v])
        }
        #[inline(always)]
        pub fn zero() -> Self {
            Lanes([0.0, 0.0])
        }
        #[inline(always)]
        pub fn mul(self, b: Self) -> Self {
            Lanes([self.0[0] * b.0[0], self.0[1] * b.0[1]])
        }
        #[inline(always)]
        pub fn add(self, b: Self) -> Self {
            Lanes([self.0[0] + b.0[0], self.0[1] + b.0[1]])
        }
        #[inline(always)]
        pub fn lo(self) -> f64 {
            self.0[0]
        }
        #[inline(always)]
        pub fn hi(self) -> f64 {
            self.0[1]
        }
    }
}

pub(crate) use imp::Lanes;

impl Lanes {
    /// Rows `i` and `i + 1` of `v`.
    #[inline(always)]
    pub fn load(v: &[f64], i: usize) -> Self {
        Lanes::new(v[i], v[i + 1])
    }

    /// `self += a * b`, lane by lane (a product, then a sum: two roundings).
    #[inline(always)]
    pub fn add_mul(&mut self, a: Self, b: Self) {
        *self = self.add(a.mul(b));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_are_scalar_arithmetic() {
        let (a, b, c) = (0.1f64, 3.7e-5f64, -2.9f64);
        let (x, y, z) = (1.0 / 3.0f64, 7.1e8f64, 1e-300f64);
        let mut acc = Lanes::new(c, z);
        acc.add_mul(Lanes::new(a, x), Lanes::new(b, y));
        assert_eq!(acc.lo().to_bits(), (c + a * b).to_bits());
        assert_eq!(acc.hi().to_bits(), (z + x * y).to_bits());
        let s = Lanes::splat(2.5).mul(Lanes::load(&[1.0, 4.0, 8.0], 1));
        assert_eq!((s.lo(), s.hi()), (10.0, 20.0));
        assert_eq!((Lanes::zero().lo(), Lanes::zero().hi()), (0.0, 0.0));
    }
}
