//! The compiled form of an expression and its evaluation on any [`Scalar`].

use std::ops::{Add, Div, Mul, Neg, Sub};

use num_complex::Complex64;

use super::compile::Lin;
use super::{Bin, Func, Un};

/// A number an expression can be evaluated on: `f64`, [`Dual`] (exact derivatives) or
/// [`Complex64`] (complex-step derivatives).
///
/// Comparisons, `abs`, `sign`, `min`, `max` and `if` look at the real part ([`Scalar::re`]);
/// a NaN real part in any of them gives NaN.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A constant.
    fn cst(x: f64) -> Self;
    /// The real part (the value).
    fn re(self) -> f64;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Tangent.
    fn tan(self) -> Self;
    /// Arc sine.
    fn asin(self) -> Self;
    /// Arc cosine.
    fn acos(self) -> Self;
    /// Arc tangent.
    fn atan(self) -> Self;
    /// Hyperbolic sine.
    fn sinh(self) -> Self;
    /// Hyperbolic cosine.
    fn cosh(self) -> Self;
    /// Hyperbolic tangent.
    fn tanh(self) -> Self;
    /// Exponential.
    fn exp(self) -> Self;
    /// Natural logarithm (NaN for a negative real argument).
    fn ln(self) -> Self;
    /// Square root (NaN for a negative real argument).
    fn sqrt(self) -> Self;
    /// Integer power.
    fn powi(self, n: i32) -> Self;
    /// Real power `self^e`.
    fn powf(self, e: Self) -> Self;
    /// Four-quadrant arc tangent of `self / x`.
    fn atan2(self, x: Self) -> Self;
    /// `sqrt(self^2 + y^2)`.
    fn hypot(self, y: Self) -> Self;
    /// Base-10 logarithm.
    fn log10(self) -> Self {
        self.ln() * Self::cst(std::f64::consts::LOG10_E)
    }
}

impl Scalar for f64 {
    #[inline]
    fn cst(x: f64) -> Self {
        x
    }
    #[inline]
    fn re(self) -> f64 {
        self
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
    fn tan(self) -> Self {
        f64::tan(self)
    }
    fn asin(self) -> Self {
        f64::asin(self)
    }
    fn acos(self) -> Self {
        f64::acos(self)
    }
    fn atan(self) -> Self {
        f64::atan(self)
    }
    fn sinh(self) -> Self {
        f64::sinh(self)
    }
    fn cosh(self) -> Self {
        f64::cosh(self)
    }
    fn tanh(self) -> Self {
        f64::tanh(self)
    }
    fn exp(self) -> Self {
        f64::exp(self)
    }
    fn ln(self) -> Self {
        f64::ln(self)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
    fn powf(self, e: Self) -> Self {
        f64::powf(self, e)
    }
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
    fn hypot(self, y: Self) -> Self {
        f64::hypot(self, y)
    }
    fn log10(self) -> Self {
        f64::log10(self)
    }
}

/// A number with `N` exact first derivatives (forward-mode automatic differentiation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual<const N: usize> {
    /// The value.
    pub v: f64,
    /// The derivatives with respect to the `N` seeds.
    pub d: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// A constant (zero derivatives).
    pub fn constant(v: f64) -> Self {
        Dual { v, d: [0.0; N] }
    }

    /// The `i`-th independent variable with value `v`.
    pub fn variable(v: f64, i: usize) -> Self {
        let mut d = [0.0; N];
        d[i] = 1.0;
        Dual { v, d }
    }

    /// `f(v)` with derivative `f'(v) = df` (chain rule).
    #[inline]
    fn chain(self, v: f64, df: f64) -> Self {
        let mut d = self.d;
        for x in &mut d {
            // a zero seed stays zero even where f' is infinite (sqrt at 0)
            if *x != 0.0 {
                *x *= df;
            }
        }
        Dual { v, d }
    }

    fn has_derivative(&self) -> bool {
        self.d.iter().any(|x| *x != 0.0)
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    fn add(mut self, o: Self) -> Self {
        self.v += o.v;
        for (a, b) in self.d.iter_mut().zip(o.d) {
            *a += b;
        }
        self
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    fn sub(mut self, o: Self) -> Self {
        self.v -= o.v;
        for (a, b) in self.d.iter_mut().zip(o.d) {
            *a -= b;
        }
        self
    }
}

impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let mut d = [0.0; N];
        for (i, x) in d.iter_mut().enumerate() {
            *x = self.d[i] * o.v + self.v * o.d[i];
        }
        Dual { v: self.v * o.v, d }
    }
}

impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let v = self.v / o.v;
        let mut d = [0.0; N];
        for (i, x) in d.iter_mut().enumerate() {
            *x = (self.d[i] - v * o.d[i]) / o.v;
        }
        Dual { v, d }
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    fn neg(self) -> Self {
        self.chain(-self.v, -1.0)
    }
}

impl<const N: usize> Scalar for Dual<N> {
    fn cst(x: f64) -> Self {
        Dual::constant(x)
    }
    fn re(self) -> f64 {
        self.v
    }
    fn sin(self) -> Self {
        let (s, c) = self.v.sin_cos();
        self.chain(s, c)
    }
    fn cos(self) -> Self {
        let (s, c) = self.v.sin_cos();
        self.chain(c, -s)
    }
    fn tan(self) -> Self {
        let t = self.v.tan();
        self.chain(t, 1.0 + t * t)
    }
    fn asin(self) -> Self {
        self.chain(self.v.asin(), 1.0 / (1.0 - self.v * self.v).sqrt())
    }
    fn acos(self) -> Self {
        self.chain(self.v.acos(), -1.0 / (1.0 - self.v * self.v).sqrt())
    }
    fn atan(self) -> Self {
        self.chain(self.v.atan(), 1.0 / (1.0 + self.v * self.v))
    }
    fn sinh(self) -> Self {
        self.chain(self.v.sinh(), self.v.cosh())
    }
    fn cosh(self) -> Self {
        self.chain(self.v.cosh(), self.v.sinh())
    }
    fn tanh(self) -> Self {
        let t = self.v.tanh();
        self.chain(t, 1.0 - t * t)
    }
    fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e)
    }
    fn ln(self) -> Self {
        self.chain(self.v.ln(), 1.0 / self.v)
    }
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        self.chain(s, 0.5 / s)
    }
    fn powi(self, n: i32) -> Self {
        if n == 0 {
            return Dual::constant(1.0);
        }
        self.chain(self.v.powi(n), f64::from(n) * self.v.powi(n - 1))
    }
    fn powf(self, e: Self) -> Self {
        let v = self.v.powf(e.v);
        // d(a^b) = b a^(b-1) da + a^b ln(a) db; each term only where its seed is non-zero, so
        // that a negative base with a constant exponent keeps a finite derivative.
        let mut out = if self.has_derivative() {
            self.chain(v, e.v * self.v.powf(e.v - 1.0))
        } else {
            Dual::constant(v)
        };
        if e.has_derivative() {
            let l = v * self.v.ln();
            for (o, de) in out.d.iter_mut().zip(e.d) {
                *o += l * de;
            }
        }
        out
    }
    fn atan2(self, x: Self) -> Self {
        let r2 = self.v * self.v + x.v * x.v;
        let mut d = [0.0; N];
        for (i, o) in d.iter_mut().enumerate() {
            *o = (x.v * self.d[i] - self.v * x.d[i]) / r2;
        }
        Dual {
            v: self.v.atan2(x.v),
            d,
        }
    }
    fn hypot(self, y: Self) -> Self {
        let h = self.v.hypot(y.v);
        let mut d = [0.0; N];
        for (i, o) in d.iter_mut().enumerate() {
            *o = (self.v * self.d[i] + y.v * y.d[i]) / h;
        }
        Dual { v: h, d }
    }
}

/// Complex numbers: `f(x + i h)` gives `f'(x) ~ Im / h` without cancellation (complex step).
impl Scalar for Complex64 {
    fn cst(x: f64) -> Self {
        Complex64::new(x, 0.0)
    }
    fn re(self) -> f64 {
        self.re
    }
    fn sin(self) -> Self {
        Complex64::sin(self)
    }
    fn cos(self) -> Self {
        Complex64::cos(self)
    }
    fn tan(self) -> Self {
        Complex64::tan(self)
    }
    fn asin(self) -> Self {
        // asin z = atan(z / sqrt(1 - z^2)) for |re z| < 1, through the stable atan below
        if self.re.abs() >= 1.0 {
            return Complex64::asin(self);
        }
        Scalar::atan(self / (Complex64::new(1.0, 0.0) - self * self).sqrt())
    }
    fn acos(self) -> Self {
        Complex64::new(std::f64::consts::FRAC_PI_2, 0.0) - Scalar::asin(self)
    }
    fn atan(self) -> Self {
        // num-complex's ln(1 + iz) - ln(1 - iz) loses a tiny imaginary part; this form keeps it
        let (x, y) = (self.re, self.im);
        Complex64::new(
            0.5 * (2.0 * x).atan2(1.0 - x * x - y * y),
            0.25 * (4.0 * y / (x * x + (1.0 - y) * (1.0 - y))).ln_1p(),
        )
    }
    fn sinh(self) -> Self {
        Complex64::sinh(self)
    }
    fn cosh(self) -> Self {
        Complex64::cosh(self)
    }
    fn tanh(self) -> Self {
        Complex64::tanh(self)
    }
    fn exp(self) -> Self {
        Complex64::exp(self)
    }
    fn ln(self) -> Self {
        if self.re < 0.0 {
            return Complex64::new(f64::NAN, f64::NAN);
        }
        Complex64::ln(self)
    }
    fn sqrt(self) -> Self {
        if self.re < 0.0 {
            return Complex64::new(f64::NAN, f64::NAN);
        }
        Complex64::sqrt(self)
    }
    fn powi(self, n: i32) -> Self {
        Complex64::powi(&self, n)
    }
    fn powf(self, e: Self) -> Self {
        if e.im == 0.0 {
            if self.re < 0.0 && e.re.fract() != 0.0 {
                return Complex64::new(f64::NAN, f64::NAN);
            }
            // real exponent: a^b with da via b a^(b-1) (defined for a negative base)
            let v = self.re.powf(e.re);
            return Complex64::new(v, e.re * self.re.powf(e.re - 1.0) * self.im);
        }
        (e * self.ln()).exp()
    }
    fn atan2(self, x: Self) -> Self {
        // atan(y / x) shifted to the right quadrant; the shift is a real constant
        let base = Scalar::atan(self / x);
        let shift = self.re.atan2(x.re) - base.re;
        base + Complex64::new(shift, 0.0)
    }
    fn hypot(self, y: Self) -> Self {
        (self * self + y * y).sqrt()
    }
}

/// One instruction of a postfix [`Program`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Op {
    Const(f64),
    Var(u32),
    /// `x_i * c`
    VarMulC(u32, f64),
    /// `top + x_i * c`
    AddVarMulC(u32, f64),
    /// `top - x_i * c`
    SubVarMulC(u32, f64),
    Neg,
    Not,
    Add,
    Sub,
    Mul,
    Div,
    /// `x * x`
    Sq,
    /// `x * x * x`
    Cube,
    /// Any other binary operator.
    Bin(Bin),
    /// `x + c`
    AddC(f64),
    /// `c - x`
    RSubC(f64),
    /// `x * c`
    MulC(f64),
    /// `x / c`
    DivC(f64),
    /// `c / x`
    RDivC(f64),
    Powi(i32),
    /// A function of its arity (min and max are pairwise).
    Call(Func),
}

/// A bound, constant-folded expression as a postfix program (see [`Expr::compile`](super::Expr::compile)).
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    pub(crate) ops: Vec<Op>,
    pub(crate) nvars: usize,
    pub(crate) depth: usize,
    pub(crate) lin: Lin,
}

/// Stack slots of a shallow program.
const SMALL_STACK: usize = 16;
/// Stack slots of any program: the height never exceeds `2 * MAX_DEPTH + 1` (each level of the
/// tree leaves at most two pending operands, for `if`).
pub(crate) const LARGE_STACK: usize = 512;

impl Program {
    /// Number of variable slots.
    pub fn nvars(&self) -> usize {
        self.nvars
    }

    /// Number of instructions.
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    /// Whether the program is empty (never: every expression has a value).
    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    /// Whether the value is affine in the variables (sound: `true` only when it is).
    pub fn is_affine(&self) -> bool {
        self.lin <= Lin::Affine
    }

    /// Whether the value does not depend on the variables.
    pub fn is_constant(&self) -> bool {
        self.lin == Lin::Const
    }

    /// The constant value, when the program is one.
    pub fn constant_value(&self) -> Option<f64> {
        match self.ops.as_slice() {
            [Op::Const(c)] => Some(*c),
            _ => None,
        }
    }

    /// The value at `vars` (`vars.len() >= nvars`; missing slots panic, a programmer error).
    #[inline]
    pub fn eval(&self, vars: &[f64]) -> f64 {
        self.eval_with(vars)
    }

    /// The value on any [`Scalar`].
    #[inline]
    pub fn eval_with<S: Scalar>(&self, vars: &[S]) -> S {
        if self.depth <= SMALL_STACK {
            let mut st = [S::cst(0.0); SMALL_STACK];
            run(&self.ops, vars, &mut st)
        } else {
            let mut st = [S::cst(0.0); LARGE_STACK];
            run(&self.ops, vars, &mut st)
        }
    }

    /// The value and its exact gradient with respect to the first `N` variables (dual numbers).
    pub fn gradient<const N: usize>(&self, vars: &[f64]) -> (f64, [f64; N]) {
        let duals: Vec<Dual<N>> = vars
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                if i < N {
                    Dual::variable(v, i)
                } else {
                    Dual::constant(v)
                }
            })
            .collect();
        let r = self.eval_with(&duals);
        (r.v, r.d)
    }
}

/// Runs a postfix program with the top of the stack cached in a local. The stack index is
/// taken modulo `N` (a power of two), so no access is out of bounds; [`Program`]'s depth is at
/// most `N`, so none wraps.
#[inline(always)]
fn run<S: Scalar, const N: usize>(ops: &[Op], vars: &[S], st: &mut [S; N]) -> S {
    // `st[..sp]` holds the values below `top`; the first push stores a dummy
    let mut sp = 0usize;
    let mut top = S::cst(0.0);
    macro_rules! push {
        ($v:expr) => {{
            st[sp % N] = $v;
            sp += 1;
        }};
    }
    macro_rules! pop {
        () => {{
            sp -= 1;
            st[sp % N]
        }};
    }
    for op in ops {
        match *op {
            Op::Const(c) => {
                push!(top);
                top = S::cst(c);
            }
            Op::Var(i) => {
                push!(top);
                top = vars[i as usize];
            }
            Op::VarMulC(i, c) => {
                push!(top);
                top = vars[i as usize] * S::cst(c);
            }
            Op::AddVarMulC(i, c) => top = top + vars[i as usize] * S::cst(c),
            Op::SubVarMulC(i, c) => top = top - vars[i as usize] * S::cst(c),
            Op::Neg => top = -top,
            Op::Not => top = apply_un(Un::Not, top),
            Op::AddC(c) => top = top + S::cst(c),
            Op::RSubC(c) => top = S::cst(c) - top,
            Op::MulC(c) => top = top * S::cst(c),
            Op::DivC(c) => top = top / S::cst(c),
            Op::RDivC(c) => top = S::cst(c) / top,
            Op::Sq => top = top * top,
            Op::Cube => top = top * top * top,
            Op::Powi(n) => top = top.powi(n),
            Op::Add => top = pop!() + top,
            Op::Sub => top = pop!() - top,
            Op::Mul => top = pop!() * top,
            Op::Div => top = pop!() / top,
            Op::Bin(b) => top = apply_bin(b, pop!(), top),
            Op::Call(f) => {
                top = match f.arity().0 {
                    1 => apply_call(f, &[top]),
                    2 => apply_call(f, &[pop!(), top]),
                    _ => {
                        let b = pop!();
                        let a = pop!();
                        apply_call(f, &[a, b, top])
                    }
                };
            }
        }
    }
    top
}

fn nan<S: Scalar>() -> S {
    S::cst(f64::NAN)
}

fn truth<S: Scalar>(b: bool) -> S {
    S::cst(if b { 1.0 } else { 0.0 })
}

/// A unary operator.
pub(crate) fn apply_un<S: Scalar>(op: Un, a: S) -> S {
    match op {
        Un::Neg => -a,
        Un::Not if a.re().is_nan() => nan(),
        Un::Not => truth(a.re() == 0.0),
    }
}

/// A binary operator; comparisons and logic on a NaN give NaN.
#[inline]
pub(crate) fn apply_bin<S: Scalar>(op: Bin, a: S, b: S) -> S {
    let (x, y) = (a.re(), b.re());
    let logic = |r: bool| {
        if x.is_nan() || y.is_nan() {
            nan()
        } else {
            truth(r)
        }
    };
    match op {
        Bin::Add => a + b,
        Bin::Sub => a - b,
        Bin::Mul => a * b,
        Bin::Div => a / b,
        Bin::Pow => a.powf(b),
        Bin::Lt => logic(x < y),
        Bin::Le => logic(x <= y),
        Bin::Gt => logic(x > y),
        Bin::Ge => logic(x >= y),
        Bin::Eq => logic(x == y),
        Bin::Ne => logic(x != y),
        Bin::And => logic(x != 0.0 && y != 0.0),
        Bin::Or => logic(x != 0.0 || y != 0.0),
    }
}

/// A function call on its arguments (min and max take two: longer calls are compiled pairwise).
pub(crate) fn apply_call<S: Scalar>(f: Func, a: &[S]) -> S {
    let x = a[0];
    match f {
        Func::Sin => x.sin(),
        Func::Cos => x.cos(),
        Func::Tan => x.tan(),
        Func::Asin => x.asin(),
        Func::Acos => x.acos(),
        Func::Atan => x.atan(),
        Func::Atan2 => x.atan2(a[1]),
        Func::Sinh => x.sinh(),
        Func::Cosh => x.cosh(),
        Func::Tanh => x.tanh(),
        Func::Exp => x.exp(),
        Func::Ln => x.ln(),
        Func::Log10 => x.log10(),
        Func::Sqrt => x.sqrt(),
        Func::Abs => {
            if x.re().is_nan() {
                nan()
            } else if x.re() < 0.0 {
                -x
            } else {
                x
            }
        }
        Func::Sign => {
            let v = x.re();
            if v.is_nan() {
                nan()
            } else {
                S::cst(if v > 0.0 {
                    1.0
                } else if v < 0.0 {
                    -1.0
                } else {
                    0.0
                })
            }
        }
        Func::Min | Func::Max => {
            let (u, v) = (x.re(), a[1].re());
            if u.is_nan() || v.is_nan() {
                nan()
            } else if (u <= v) == (f == Func::Min) {
                x
            } else {
                a[1]
            }
        }
        Func::Pow => x.powf(a[1]),
        Func::Hypot => x.hypot(a[1]),
        Func::If => {
            let c = x.re();
            if c.is_nan() {
                nan()
            } else if c != 0.0 {
                a[1]
            } else {
                a[2]
            }
        }
    }
}
