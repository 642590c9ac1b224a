//! Problem traits: the right-hand side of `x' = f(t, x)` and stop events, on plain slices so
//! that evaluating them needs no allocation.

/// An ordinary differential equation `x' = f(t, x)` of fixed dimension.
///
/// Integrators call [`rhs`](OdeSystem::rhs) with slices of length [`dim`](OdeSystem::dim).
/// Where the right-hand side jumps at a known time (a force pulse switching on or off), pass that
/// time as a breakpoint to the integrator and make `rhs` right-continuous there: at `t` equal to
/// the breakpoint return the value *after* the jump (e.g. a pulse active for `t_on <= t < t_off`).
pub trait OdeSystem {
    /// Number of states.
    fn dim(&self) -> usize;
    /// Writes `f(t, x)` into `dx` (`x.len() == dx.len() == dim()`).
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]);
    /// How many trailing states are quadratures: no component of `f` depends on them (an
    /// integrated cost). An implicit method's Jacobian skips their (zero) columns. Default 0.
    fn quadratures(&self) -> usize {
        0
    }
    /// Writes the Jacobian `df/dx` at `(t, x)` into `jac` (row-major `dim x dim`), given
    /// `f = f(t, x)`, and returns `true`; or returns `false` (the default: no analytic
    /// Jacobian), and an implicit method takes it by finite differences instead. The columns of
    /// the trailing quadrature states must be zero.
    fn jacobian(&self, _t: f64, _x: &[f64], _f: &[f64], _jac: &mut [f64]) -> bool {
        false
    }
}

/// Stop events: functions `g_i(t, x)` whose sign change ends a run.
///
/// Convention: the run is alive while every `g_i > 0`. It stops at the first time at which some
/// `g_i` becomes `<= 0`; that includes the initial time, so an event already violated at `t0`
/// (`g_i(t0, x0) <= 0`) stops the run at once. Write a travel limit `|x| < L` as the two events
/// `L - x` and `L + x`. A sign change that starts and ends inside one integrator step (`g` dips
/// below zero and comes back) is not seen; limit the step size if that matters.
pub trait StopEvents {
    /// Number of event functions.
    fn count(&self) -> usize;
    /// Writes `g_i(t, x)` into `g` (`g.len() == count()`).
    fn eval(&self, t: f64, x: &[f64], g: &mut [f64]);
}

/// No stop events.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NoEvents;

impl StopEvents for NoEvents {
    fn count(&self) -> usize {
        0
    }
    fn eval(&self, _t: f64, _x: &[f64], _g: &mut [f64]) {}
}

impl StopEvents for () {
    fn count(&self) -> usize {
        0
    }
    fn eval(&self, _t: f64, _x: &[f64], _g: &mut [f64]) {}
}

/// An [`OdeSystem`] from a closure `f(t, x, dx)` and a dimension.
#[derive(Debug, Clone, Copy)]
pub struct FnSystem<F> {
    dim: usize,
    f: F,
}

impl<F: Fn(f64, &[f64], &mut [f64])> FnSystem<F> {
    /// Wraps the closure `f(t, x, dx)` as a system with `dim` states.
    pub fn new(dim: usize, f: F) -> Self {
        Self { dim, f }
    }
}

impl<F: Fn(f64, &[f64], &mut [f64])> OdeSystem for FnSystem<F> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        (self.f)(t, x, dx)
    }
}

/// [`StopEvents`] from a closure `g(t, x, out)` and a count.
#[derive(Debug, Clone, Copy)]
pub struct FnEvents<G> {
    count: usize,
    g: G,
}

impl<G: Fn(f64, &[f64], &mut [f64])> FnEvents<G> {
    /// Wraps the closure `g(t, x, out)` as `count` event functions.
    pub fn new(count: usize, g: G) -> Self {
        Self { count, g }
    }
}

impl<G: Fn(f64, &[f64], &mut [f64])> StopEvents for FnEvents<G> {
    fn count(&self) -> usize {
        self.count
    }
    fn eval(&self, t: f64, x: &[f64], g: &mut [f64]) {
        (self.g)(t, x, g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closure_adapters_forward_calls() {
        let sys = FnSystem::new(2, |t: f64, x: &[f64], dx: &mut [f64]| {
            dx[0] = x[1] * t;
            dx[1] = -x[0];
        });
        let mut dx = [0.0; 2];
        sys.rhs(2.0, &[1.0, 3.0], &mut dx);
        assert_eq!(sys.dim(), 2);
        assert!((dx[0] - 6.0).abs() < 1e-15 && (dx[1] + 1.0).abs() < 1e-15);
        let ev = FnEvents::new(1, |_t: f64, x: &[f64], g: &mut [f64]| g[0] = x[0] - 0.5);
        let mut g = [0.0];
        ev.eval(0.0, &[2.0, 0.0], &mut g);
        assert_eq!(ev.count(), 1);
        assert!((g[0] - 1.5).abs() < 1e-15);
        assert_eq!(NoEvents.count(), 0);
        assert_eq!(().count(), 0);
    }
}
