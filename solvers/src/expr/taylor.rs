//! [`Taylor2`]: a number carrying its first and second derivative along one variable
//! (forward-mode differentiation to second order), so that one evaluation of a [`Program`]
//! in `t` gives `f(t)`, `f'(t)` and `f''(t)` exactly (to round-off; no step size).
//!
//! Every operation applies the second-order chain rule: for `y = g(x)`,
//! `y' = g'(x) x'` and `y'' = g''(x) x'^2 + g'(x) x''`; products and quotients use Leibniz'
//! rule. As for [`Dual`](super::Dual), a zero seed stays zero even where `g'` is infinite
//! (`sqrt` at 0), so a constant sub-expression never poisons the derivatives.
//!
//! [`Program`]: super::Program
//!
//! ```
//! use solvers::expr::{Binding, Expr, Taylor2};
//! let e = Expr::parse("0.3 * sin(2 * pi * t)").unwrap();
//! let p = e.compile(&[Binding::Var(0)], 1);
//! let y = p.eval_with(&[Taylor2::variable(0.1)]);
//! let w = 2.0 * std::f64::consts::PI;
//! assert!((y.v - 0.3 * (w * 0.1).sin()).abs() < 1e-15);
//! assert!((y.d1 - 0.3 * w * (w * 0.1).cos()).abs() < 1e-14);
//! assert!((y.d2 + 0.3 * w * w * (w * 0.1).sin()).abs() < 1e-13);
//! ```

use std::ops::{Add, Div, Mul, Neg, Sub};

use super::Scalar;

/// A value with its first and second derivative with respect to one variable.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Taylor2 {
    /// The value.
    pub v: f64,
    /// The first derivative.
    pub d1: f64,
    /// The second derivative.
    pub d2: f64,
}

impl Taylor2 {
    /// A constant (zero derivatives).
    pub fn constant(v: f64) -> Self {
        Taylor2 {
            v,
            d1: 0.0,
            d2: 0.0,
        }
    }

    /// The independent variable with value `v` (`d1 = 1`, `d2 = 0`).
    pub fn variable(v: f64) -> Self {
        Taylor2 {
            v,
            d1: 1.0,
            d2: 0.0,
        }
    }

    /// `(value, first, second derivative)`.
    pub fn parts(self) -> [f64; 3] {
        [self.v, self.d1, self.d2]
    }

    /// `g(self)` from `g = g(x)`, `g1 = g'(x)`, `g2 = g''(x)` (second-order chain rule).
    #[inline]
    fn chain(self, g: f64, g1: f64, g2: f64) -> Self {
        let mut d1 = 0.0;
        let mut d2 = 0.0;
        if self.d1 != 0.0 {
            d1 = g1 * self.d1;
            d2 = g2 * self.d1 * self.d1;
        }
        if self.d2 != 0.0 {
            d2 += g1 * self.d2;
        }
        Taylor2 { v: g, d1, d2 }
    }

    fn has_derivative(&self) -> bool {
        self.d1 != 0.0 || self.d2 != 0.0
    }
}

impl Add for Taylor2 {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Taylor2 {
            v: self.v + o.v,
            d1: self.d1 + o.d1,
            d2: self.d2 + o.d2,
        }
    }
}

impl Sub for Taylor2 {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Taylor2 {
            v: self.v - o.v,
            d1: self.d1 - o.d1,
            d2: self.d2 - o.d2,
        }
    }
}

impl Mul for Taylor2 {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Taylor2 {
            v: self.v * o.v,
            d1: self.d1 * o.v + self.v * o.d1,
            d2: self.d2 * o.v + 2.0 * self.d1 * o.d1 + self.v * o.d2,
        }
    }
}

impl Div for Taylor2 {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let v = self.v / o.v;
        let d1 = (self.d1 - v * o.d1) / o.v;
        let d2 = (self.d2 - 2.0 * d1 * o.d1 - v * o.d2) / o.v;
        Taylor2 { v, d1, d2 }
    }
}

impl Neg for Taylor2 {
    type Output = Self;
    fn neg(self) -> Self {
        Taylor2 {
            v: -self.v,
            d1: -self.d1,
            d2: -self.d2,
        }
    }
}

impl Scalar for Taylor2 {
    fn cst(x: f64) -> Self {
        Taylor2::constant(x)
    }
    fn re(self) -> f64 {
        self.v
    }
    fn sin(self) -> Self {
        let (s, c) = self.v.sin_cos();
        self.chain(s, c, -s)
    }
    fn cos(self) -> Self {
        let (s, c) = self.v.sin_cos();
        self.chain(c, -s, -c)
    }
    fn tan(self) -> Self {
        let t = self.v.tan();
        let sec2 = 1.0 + t * t;
        self.chain(t, sec2, 2.0 * t * sec2)
    }
    fn asin(self) -> Self {
        let r = 1.0 - self.v * self.v;
        let g1 = 1.0 / r.sqrt();
        self.chain(self.v.asin(), g1, self.v * g1 / r)
    }
    fn acos(self) -> Self {
        let r = 1.0 - self.v * self.v;
        let g1 = 1.0 / r.sqrt();
        self.chain(self.v.acos(), -g1, -self.v * g1 / r)
    }
    fn atan(self) -> Self {
        let r = 1.0 + self.v * self.v;
        self.chain(self.v.atan(), 1.0 / r, -2.0 * self.v / (r * r))
    }
    fn sinh(self) -> Self {
        let (s, c) = (self.v.sinh(), self.v.cosh());
        self.chain(s, c, s)
    }
    fn cosh(self) -> Self {
        let (s, c) = (self.v.sinh(), self.v.cosh());
        self.chain(c, s, c)
    }
    fn tanh(self) -> Self {
        let t = self.v.tanh();
        let g1 = 1.0 - t * t;
        self.chain(t, g1, -2.0 * t * g1)
    }
    fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e, e)
    }
    fn ln(self) -> Self {
        let r = 1.0 / self.v;
        self.chain(self.v.ln(), r, -r * r)
    }
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        self.chain(s, 0.5 / s, -0.25 / (s * self.v))
    }
    fn powi(self, n: i32) -> Self {
        match n {
            0 => Taylor2::constant(1.0),
            1 => self,
            _ => {
                let nf = f64::from(n);
                self.chain(
                    self.v.powi(n),
                    nf * self.v.powi(n - 1),
                    nf * (nf - 1.0) * self.v.powi(n - 2),
                )
            }
        }
    }
    fn powf(self, e: Self) -> Self {
        if !e.has_derivative() {
            // a^b with a constant exponent: defined for a negative base where b is whole
            let b = e.v;
            if !self.has_derivative() {
                return Taylor2::constant(self.v.powf(b));
            }
            return self.chain(
                self.v.powf(b),
                b * self.v.powf(b - 1.0),
                b * (b - 1.0) * self.v.powf(b - 2.0),
            );
        }
        // a variable exponent: a^b = exp(b ln a) (a > 0)
        (e * self.ln()).exp()
    }
    fn atan2(self, x: Self) -> Self {
        let y = self;
        let r2 = y.v * y.v + x.v * x.v;
        let num = x.v * y.d1 - y.v * x.d1;
        let d1 = num / r2;
        let dnum = x.v * y.d2 - y.v * x.d2;
        let dr2 = 2.0 * (x.v * x.d1 + y.v * y.d1);
        let d2 = (dnum * r2 - num * dr2) / (r2 * r2);
        Taylor2 {
            v: y.v.atan2(x.v),
            d1,
            d2,
        }
    }
    fn hypot(self, y: Self) -> Self {
        let mut h = (self * self + y * y).sqrt();
        h.v = self.v.hypot(y.v);
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::{Binding, Expr};

    /// `f(t)`, `f'(t)`, `f''(t)` of a formula in `t`.
    fn jet(src: &str, t: f64) -> [f64; 3] {
        let e = Expr::parse(src).unwrap();
        let bind: Vec<Binding> = e.symbols().iter().map(|_| Binding::Var(0)).collect();
        e.compile(&bind, 1)
            .eval_with(&[Taylor2::variable(t)])
            .parts()
    }

    /// Fourth-order central differences of the value (step 1e-3: truncation ~1e-12 and
    /// round-off ~1e-13 / 1e-10 relative for the first / second derivative).
    fn fd(src: &str, t: f64) -> [f64; 3] {
        let e = Expr::parse(src).unwrap();
        let bind: Vec<Binding> = e.symbols().iter().map(|_| Binding::Var(0)).collect();
        let p = e.compile(&bind, 1);
        let f = |x: f64| p.eval(&[x]);
        let h = 1e-3;
        let (f1, f2) = (f(t + h) - f(t - h), f(t + 2.0 * h) - f(t - 2.0 * h));
        let (s1, s2) = (f(t + h) + f(t - h), f(t + 2.0 * h) + f(t - 2.0 * h));
        [
            f(t),
            (8.0 * f1 - f2) / (12.0 * h),
            (16.0 * s1 - s2 - 30.0 * f(t)) / (12.0 * h * h),
        ]
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1.0)
    }

    #[test]
    fn closed_forms() {
        let t: f64 = 0.37;
        let w = 2.0 * std::f64::consts::PI * 1.2;
        let [v, d1, d2] = jet("0.3 * sin(2 * pi * 1.2 * t)", t);
        assert!(close(v, 0.3 * (w * t).sin(), 1e-15));
        assert!(close(d1, 0.3 * w * (w * t).cos(), 1e-14));
        assert!(close(d2, -0.3 * w * w * (w * t).sin(), 1e-14));
        // a product and a quotient: t^2 e^-t and 1 / (1 + t^2)
        let [v, d1, d2] = jet("t^2 * exp(-t)", t);
        let e = (-t).exp();
        assert!(close(v, t * t * e, 1e-15));
        assert!(close(d1, (2.0 * t - t * t) * e, 1e-14));
        assert!(close(d2, (2.0 - 4.0 * t + t * t) * e, 1e-14));
        let [v, d1, d2] = jet("1 / (1 + t^2)", t);
        let r = 1.0 + t * t;
        assert!(close(v, 1.0 / r, 1e-15));
        assert!(close(d1, -2.0 * t / (r * r), 1e-14));
        assert!(close(d2, (6.0 * t * t - 2.0) / (r * r * r), 1e-14));
        // the constant pi and a constant sub-expression keep zero derivatives
        assert_eq!(jet("sqrt(pi) + 0 * t", t)[1], 0.0);
    }

    #[test]
    fn every_function_against_finite_differences() {
        let cases = [
            "sin(t) * cos(2 * t)",
            "tan(t)",
            "asin(t)",
            "acos(t)",
            "atan(3 * t)",
            "sinh(t) + cosh(t) * tanh(t)",
            "exp(t) / ln(2 + t)",
            "log10(2 + t)",
            "sqrt(1 + t^3)",
            "t^5 - t^-2",
            "pow(t, 2.5)",
            "(1 + t)^(2 * t)",
            "atan2(sin(3 * t), cos(t) + 2)",
            "hypot(t, 1 - t^2)",
            "abs(t - 1) + max(t, 0.2) * min(t, 3)",
            "if(t < 0.5, t^2, 0.25 * t)",
        ];
        for src in cases {
            for t in [0.37, 0.55, 0.71] {
                let a = jet(src, t);
                let b = fd(src, t);
                assert!(close(a[0], b[0], 1e-14), "{src} at {t}: {a:?} vs {b:?}");
                assert!(close(a[1], b[1], 1e-9), "{src} at {t}: {a:?} vs {b:?}");
                assert!(close(a[2], b[2], 1e-7), "{src} at {t}: {a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn agrees_with_dual_numbers_on_the_first_derivative() {
        let e = Expr::parse("exp(-0.5 * t) * sin(7 * t + 0.2) / (2 + cos(t))").unwrap();
        let p = e.compile(&[Binding::Var(0)], 1);
        for t in [0.0, 0.4, 1.9] {
            let (v, g) = p.gradient::<1>(&[t]);
            let j = p.eval_with(&[Taylor2::variable(t)]);
            assert!(close(j.v, v, 1e-15) && close(j.d1, g[0], 1e-14), "{t}");
        }
    }

    #[test]
    fn a_zero_seed_stays_zero_where_the_derivative_is_infinite() {
        let y = Taylor2::constant(0.0).sqrt();
        assert_eq!((y.v, y.d1, y.d2), (0.0, 0.0, 0.0));
        let y = Taylor2::constant(-2.0).powf(Taylor2::constant(3.0));
        assert_eq!(y.parts(), [-8.0, 0.0, 0.0]);
    }
}
