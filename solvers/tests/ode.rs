//! Accuracy tests of the `ode` module against closed forms, the paper's closed loop and
//! independent references (scipy, nalgebra's `Matrix::exp`).

use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use solvers::ode::{
    DiscreteLti, Dopri5, Dopri5Settings, FnEvents, FnSystem, NoEvents, OdeStatus, Rk4, expm,
    van_loan_cost, zoh,
};

/// The paper's linearised cart-pole (section IV) and its LQR gain (Q = I, R = 0.1).
#[allow(non_snake_case)]
fn paper_plant() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    use solvers::test_models::paper;
    (paper::a(), paper::b(), paper::k())
}

fn grid(t0: f64, dt: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| t0 + dt * i as f64).collect()
}

fn linear_system(a: &DMatrix<f64>) -> FnSystem<impl Fn(f64, &[f64], &mut [f64])> {
    let n = a.nrows();
    let rows: Vec<f64> = a.transpose().as_slice().to_vec();
    FnSystem::new(n, move |_t: f64, x: &[f64], dx: &mut [f64]| {
        for i in 0..n {
            dx[i] = rows[i * n..(i + 1) * n]
                .iter()
                .zip(x)
                .map(|(a, x)| a * x)
                .sum();
        }
    })
}

#[test]
fn exponential_decay_matches_closed_form() {
    let sys = FnSystem::new(1, |_t: f64, x: &[f64], dx: &mut [f64]| dx[0] = -2.0 * x[0]);
    let mut s = Dopri5::new(1, Dopri5Settings::default()).unwrap();
    let t = grid(0.0, 0.05, 101);
    let mut out = vec![0.0; t.len()];
    let r = s
        .integrate(&sys, 0.0, &[3.0], &t, &mut out, &NoEvents, &[])
        .unwrap();
    assert_eq!(r.status, OdeStatus::Completed);
    assert_eq!(r.n_out, t.len());
    assert!((r.t_end - 5.0).abs() < 1e-15);
    for (ti, xi) in t.iter().zip(&out) {
        let exact = 3.0 * (-2.0 * ti).exp();
        assert!(
            (xi - exact).abs() <= 1e-6 * exact + 1e-8,
            "t {ti}: {xi} vs {exact}"
        );
    }
    assert!((s.state()[0] - 3.0 * (-10.0f64).exp()).abs() < 1e-8);
    // Work snapshot: a smooth scalar problem over 10 time constants needs few steps.
    assert!(r.stats.steps > 5 && r.stats.steps < 60, "{:?}", r.stats);
    assert_eq!(
        r.stats.rhs_evals,
        6 * (r.stats.steps + r.stats.rejected) + 2
    );
}

#[test]
fn harmonic_oscillator_error_scales_with_rtol() {
    let sys = FnSystem::new(2, |_t: f64, x: &[f64], dx: &mut [f64]| {
        dx[0] = x[1];
        dx[1] = -x[0];
    });
    let t = grid(0.0, 0.1, 201);
    let mut out = vec![0.0; 2 * t.len()];
    let mut errs = Vec::new();
    for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let set = Dopri5Settings::default().with_tolerances(rtol, rtol * 1e-3);
        let mut s = Dopri5::new(2, set).unwrap();
        let r = s
            .integrate(&sys, 0.0, &[1.0, 0.0], &t, &mut out, &NoEvents, &[])
            .unwrap();
        assert_eq!(r.status, OdeStatus::Completed);
        let err = t
            .iter()
            .enumerate()
            .map(|(i, ti)| {
                (out[2 * i] - ti.cos())
                    .abs()
                    .max((out[2 * i + 1] + ti.sin()).abs())
            })
            .fold(0.0, f64::max);
        // Over ~3 periods the global error stays within a small multiple of rtol.
        assert!(err < 50.0 * rtol, "rtol {rtol}: err {err}");
        errs.push(err);
    }
    // Tighter tolerance, smaller error: at least a factor 20 per two decades.
    for w in errs.windows(2) {
        assert!(w[1] < w[0] / 20.0, "{errs:?}");
    }
}

#[test]
#[allow(non_snake_case)]
fn paper_closed_loop_dopri5_and_exact_discretisation_agree_with_expm() {
    let (A, B, K) = paper_plant();
    let acl = &A - &B * &K;
    let x0 = [0.0, 0.0, 0.2, 0.0];
    let h = 0.002;
    let steps = 2000;
    let t = grid(0.0, h, steps + 1);
    let x0v = DMatrix::from_column_slice(4, 1, &x0);
    // Reference: expm((A - BK) t) x0 at every sample, one exponential per sample.
    let reference: Vec<DMatrix<f64>> = t
        .iter()
        .map(|&ti| expm(&(&acl * ti)).unwrap() * &x0v)
        .collect();

    let set = Dopri5Settings::default().with_tolerances(1e-8, 1e-10);
    let mut s = Dopri5::new(4, set).unwrap();
    let mut out = vec![0.0; 4 * t.len()];
    let r = s
        .integrate(&linear_system(&acl), 0.0, &x0, &t, &mut out, &NoEvents, &[])
        .unwrap();
    assert_eq!((r.status, r.n_out), (OdeStatus::Completed, t.len()));

    let ad = expm(&(&acl * h)).unwrap();
    let lti = DiscreteLti::from_matrices(&ad, &DMatrix::zeros(4, 0)).unwrap();
    let mut traj = vec![0.0; 4 * t.len()];
    lti.simulate(&x0, steps, |_, _, _| {}, &mut traj).unwrap();

    let (mut e_ode, mut e_lti) = (0.0f64, 0.0f64);
    for (k, xr) in reference.iter().enumerate() {
        for i in 0..4 {
            e_ode = e_ode.max((out[4 * k + i] - xr[i]).abs());
            e_lti = e_lti.max((traj[4 * k + i] - xr[i]).abs());
        }
    }
    assert!(e_ode < 1e-6, "dopri5 max error {e_ode}");
    assert!(e_lti < 1e-6, "discrete max error {e_lti}");
    // The loop is stable and settles: the pendulum angle ends near zero.
    assert!(reference[steps][2].abs() < 1e-2);
}

#[test]
#[allow(non_snake_case)]
fn sampled_loop_open_loop_zoh_equals_closed_loop_exact() {
    // u = -K x held over each 2 ms sample on the open-loop (Ad, Bd) must equal RK4 on the same
    // sampled-data loop (input held constant in the rhs) to RK4's accuracy.
    let (A, B, K) = paper_plant();
    let h = 0.002;
    let lti = DiscreteLti::from_continuous(&A, &B, h).unwrap();
    let k: Vec<f64> = K.iter().copied().collect();
    let steps = 2000;
    let mut traj = vec![0.0; 4 * (steps + 1)];
    let x0 = [0.0, 0.0, 0.2, 0.0];
    let kk = k.clone();
    lti.simulate(
        &x0,
        steps,
        |_, x, u| u[0] = -(0..4).map(|j| kk[j] * x[j]).sum::<f64>(),
        &mut traj,
    )
    .unwrap();

    let a: Vec<f64> = A.transpose().as_slice().to_vec();
    let b: Vec<f64> = B.iter().copied().collect();
    let mut rk = Rk4::new(4).unwrap();
    let mut x = x0;
    let mut err = 0.0f64;
    for step in 0..steps {
        let u = -(0..4).map(|j| k[j] * x[j]).sum::<f64>();
        let sys = FnSystem::new(4, |_t: f64, x: &[f64], dx: &mut [f64]| {
            for i in 0..4 {
                dx[i] = (0..4).map(|j| a[4 * i + j] * x[j]).sum::<f64>() + b[i] * u;
            }
        });
        rk.step_inplace(&sys, step as f64 * h, &mut x, h).unwrap();
        for i in 0..4 {
            err = err.max((x[i] - traj[4 * (step + 1) + i]).abs());
        }
    }
    assert!(err < 1e-9, "rk4 vs exact zoh: {err}");
}

#[test]
fn falling_ball_event_time() {
    let g = 9.81;
    let sys = FnSystem::new(2, move |_t: f64, x: &[f64], dx: &mut [f64]| {
        dx[0] = x[1];
        dx[1] = -g;
    });
    let floor = FnEvents::new(1, |_t: f64, x: &[f64], out: &mut [f64]| out[0] = x[0]);
    let mut s = Dopri5::new(2, Dopri5Settings::default()).unwrap();
    let t = grid(0.0, 0.01, 201);
    let mut out = vec![0.0; 2 * t.len()];
    let r = s
        .integrate(&sys, 0.0, &[1.0, 0.0], &t, &mut out, &floor, &[])
        .unwrap();
    let t_hit = (2.0 / g).sqrt();
    let OdeStatus::Event { index, t: te } = r.status else {
        panic!("{:?}", r.status)
    };
    assert_eq!(index, 0);
    assert!((te - t_hit).abs() < 1e-9, "{te} vs {t_hit}");
    assert_eq!(r.t_end, te);
    // Rows up to the event are written, none after.
    assert_eq!(r.n_out, t.iter().filter(|&&ti| ti <= te).count());
    assert!(s.state()[0].abs() < 1e-8 && (s.state()[1] + g * t_hit).abs() < 1e-8);
}

#[test]
fn pendulum_angle_limit_event_matches_quadrature() {
    // theta'' = -sin(theta), theta(0) = 0, omega(0) = 1.5; stop at theta = 1 rad.
    // Reference: t = int_0^1 dth / sqrt(1.5^2 - 2 (1 - cos th)) by scipy.integrate.quad.
    let t_ref = 0.7254250913465597;
    let sys = FnSystem::new(2, |_t: f64, x: &[f64], dx: &mut [f64]| {
        dx[0] = x[1];
        dx[1] = -x[0].sin();
    });
    // Two limits |theta| < 1; the second (lower) never fires.
    let limits = FnEvents::new(2, |_t: f64, x: &[f64], g: &mut [f64]| {
        g[0] = 1.0 - x[0];
        g[1] = 1.0 + x[0];
    });
    let set = Dopri5Settings::default().with_tolerances(1e-10, 1e-12);
    let mut s = Dopri5::new(2, set).unwrap();
    let t = grid(0.0, 0.1, 51);
    let mut out = vec![0.0; 2 * t.len()];
    let r = s
        .integrate(&sys, 0.0, &[0.0, 1.5], &t, &mut out, &limits, &[])
        .unwrap();
    let OdeStatus::Event { index, t: te } = r.status else {
        panic!("{:?}", r.status)
    };
    assert_eq!(index, 0);
    assert!((te - t_ref).abs() < 1e-8, "{te} vs {t_ref}");
    assert!((s.state()[0] - 1.0).abs() < 1e-9);
}

#[test]
fn event_in_first_step_and_at_t0() {
    let sys = FnSystem::new(1, |_t: f64, _x: &[f64], dx: &mut [f64]| dx[0] = 1.0);
    let ev = FnEvents::new(1, |_t: f64, x: &[f64], g: &mut [f64]| g[0] = 1e-7 - x[0]);
    let mut s = Dopri5::new(1, Dopri5Settings::default()).unwrap();
    let t = [0.0, 1.0];
    let mut out = [0.0; 2];
    let r = s
        .integrate(&sys, 0.0, &[0.0], &t, &mut out, &ev, &[])
        .unwrap();
    let OdeStatus::Event { index: 0, t: te } = r.status else {
        panic!("{:?}", r.status)
    };
    assert!((te - 1e-7).abs() < 1e-12, "{te}");
    assert_eq!(r.stats.steps, 1);
    assert_eq!(r.n_out, 1);
    // Already violated at t0: stops at once without stepping.
    let r = s
        .integrate(&sys, 0.0, &[2e-7], &t, &mut out, &ev, &[])
        .unwrap();
    assert_eq!(r.status, OdeStatus::Event { index: 0, t: 0.0 });
    assert_eq!((r.stats.steps, r.n_out), (0, 1));
    assert!((out[0] - 2e-7).abs() < 1e-20);
}

/// x' = -x + a [t_on <= t < t_off], x(0) = x0, in closed form.
fn pulse_exact(t: f64, x0: f64, a: f64, t_on: f64, t_off: f64) -> f64 {
    let free = x0 * (-t).exp();
    if t < t_on {
        free
    } else if t < t_off {
        free + a * (1.0 - (-(t - t_on)).exp())
    } else {
        free + a * ((-(t - t_off)).exp() - (-(t - t_on)).exp())
    }
}

#[test]
fn breakpoints_resolve_a_rectangular_pulse() {
    let (a, t_on, t_off) = (5.0, 1.3, 1.5);
    let sys = FnSystem::new(1, move |t: f64, x: &[f64], dx: &mut [f64]| {
        dx[0] = -x[0] + if (t_on..t_off).contains(&t) { a } else { 0.0 };
    });
    let t = grid(0.0, 0.01, 401);
    let mut out = vec![0.0; t.len()];
    let max_err = |out: &[f64]| {
        t.iter()
            .zip(out)
            .map(|(&ti, xi)| (xi - pulse_exact(ti, 1.0, a, t_on, t_off)).abs())
            .fold(0.0, f64::max)
    };
    let set = Dopri5Settings::default().with_tolerances(1e-8, 1e-10);
    let mut s = Dopri5::new(1, set).unwrap();
    let r = s
        .integrate(&sys, 0.0, &[1.0], &t, &mut out, &NoEvents, &[t_on, t_off])
        .unwrap();
    assert_eq!(r.status, OdeStatus::Completed);
    let with_bp = max_err(&out);
    let r_free = s
        .integrate(&sys, 0.0, &[1.0], &t, &mut out, &NoEvents, &[])
        .unwrap();
    assert_eq!(r_free.status, OdeStatus::Completed);
    let without = max_err(&out);
    assert!(with_bp < 1e-7, "with breakpoints: {with_bp}");
    // Without breakpoints the steps straddle the jumps: the error is orders of magnitude worse.
    assert!(
        without > 100.0 * with_bp,
        "without {without} vs with {with_bp}"
    );
    // A breakpoint outside the interval and duplicates are harmless.
    let r = s.integrate(
        &sys,
        0.0,
        &[1.0],
        &t,
        &mut out,
        &NoEvents,
        &[-1.0, t_on, t_on, t_off, 9.0],
    );
    assert_eq!(r.unwrap().status, OdeStatus::Completed);
    assert!(max_err(&out) < 1e-7);
}

#[test]
fn events_and_breakpoints_together() {
    // The pulse pushes x up; stop when x reaches 2.5, which happens during the pulse.
    let (a, t_on, t_off) = (5.0, 1.3, 2.2);
    let sys = FnSystem::new(1, move |t: f64, x: &[f64], dx: &mut [f64]| {
        dx[0] = -x[0] + if (t_on..t_off).contains(&t) { a } else { 0.0 };
    });
    let level = 2.5;
    let ev = FnEvents::new(1, move |_t: f64, x: &[f64], g: &mut [f64]| {
        g[0] = level - x[0]
    });
    // Closed form: x0 e^{-t} + a (1 - e^{-(t - t_on)}) = level  =>  e^{-t} (x0 - a e^{t_on}) = level - a.
    let x0 = 1.0f64;
    let t_hit = -((level - a) / (x0 - a * t_on.exp())).ln();
    assert!(t_hit > t_on && t_hit < t_off);
    let set = Dopri5Settings::default().with_tolerances(1e-9, 1e-12);
    let mut s = Dopri5::new(1, set).unwrap();
    let t = grid(0.0, 0.01, 301);
    let mut out = vec![0.0; t.len()];
    let r = s
        .integrate(&sys, 0.0, &[x0], &t, &mut out, &ev, &[t_on, t_off])
        .unwrap();
    let OdeStatus::Event { index: 0, t: te } = r.status else {
        panic!("{:?}", r.status)
    };
    assert!((te - t_hit).abs() < 1e-8, "{te} vs {t_hit}");
    for (i, &ti) in t[..r.n_out].iter().enumerate() {
        assert!((out[i] - pulse_exact(ti, x0, a, t_on, t_off)).abs() < 1e-8);
    }
}

#[test]
fn undamped_pendulum_conserves_energy() {
    let sys = FnSystem::new(2, |_t: f64, x: &[f64], dx: &mut [f64]| {
        dx[0] = x[1];
        dx[1] = -x[0].sin();
    });
    let energy = |x: &[f64]| 0.5 * x[1] * x[1] - x[0].cos();
    let period = 6.699975664370452; // 4 K(sin^2(1/2)) for amplitude 1 rad (scipy ellipk)
    let t = grid(0.0, period / 50.0, 501);
    let mut out = vec![0.0; 2 * t.len()];
    let x0 = [1.0, 0.0];
    let e0 = energy(&x0);
    for rtol in [1e-6, 1e-9] {
        let set = Dopri5Settings::default().with_tolerances(rtol, rtol * 1e-3);
        let mut s = Dopri5::new(2, set).unwrap();
        let r = s
            .integrate(&sys, 0.0, &x0, &t, &mut out, &NoEvents, &[])
            .unwrap();
        assert_eq!(r.status, OdeStatus::Completed);
        let drift = out
            .chunks(2)
            .map(|x| (energy(x) - e0).abs())
            .fold(0.0, f64::max);
        assert!(drift < 10.0 * rtol, "rtol {rtol}: energy drift {drift}");
        // After 10 periods the pendulum is back at its amplitude.
        assert!((s.state()[0] - 1.0).abs() < 100.0 * rtol, "{:?}", s.state());
    }
}

#[test]
fn blow_up_returns_a_failure_status() {
    // x' = x^2, x(0) = 1 has x = 1 / (1 - t): singular at t = 1.
    let sys = FnSystem::new(1, |_t: f64, x: &[f64], dx: &mut [f64]| dx[0] = x[0] * x[0]);
    let mut s = Dopri5::new(1, Dopri5Settings::default()).unwrap();
    let t = grid(0.0, 0.1, 21);
    let mut out = vec![0.0; t.len()];
    let r = s
        .integrate(&sys, 0.0, &[1.0], &t, &mut out, &NoEvents, &[])
        .unwrap();
    assert!(!r.status.is_success(), "{:?}", r.status);
    // The numerical solution's singularity sits within round-off of rtol from t = 1.
    assert!((r.t_end - 1.0).abs() < 1e-3, "{:?}", r);
    assert!((10..=11).contains(&r.n_out), "{:?}", r); // rows t = 0.0 .. 0.9 (and maybe 1.0)
    for (ti, xi) in t[..10].iter().zip(&out) {
        assert!((xi - 1.0 / (1.0 - ti)).abs() < 1e-5 / (1.0 - ti).powi(2));
    }
    // With a step cap the same run ends in MaxSteps.
    let mut capped = Dopri5::new(1, Dopri5Settings::default().with_max_steps(50)).unwrap();
    let r = capped
        .integrate(&sys, 0.0, &[1.0], &t, &mut out, &NoEvents, &[])
        .unwrap();
    assert!(
        matches!(r.status, OdeStatus::MaxSteps { .. }),
        "{:?}",
        r.status
    );
    // A rhs that returns NaN past a point ends in NonFinite.
    let nan_sys = FnSystem::new(1, |t: f64, _x: &[f64], dx: &mut [f64]| {
        dx[0] = if t < 0.5 { 1.0 } else { f64::NAN };
    });
    let r = s
        .integrate(&nan_sys, 0.0, &[0.0], &t, &mut out, &NoEvents, &[])
        .unwrap();
    let OdeStatus::NonFinite { t: tf } = r.status else {
        panic!("{:?}", r.status)
    };
    assert!(tf <= 0.5 && tf > 0.49, "{tf}");
}

#[test]
fn rk4_converges_with_order_four() {
    // x' = -x + sin(t), x(0) = 1: x = 1.5 e^{-t} + (sin t - cos t) / 2.
    let sys = FnSystem::new(1, |t: f64, x: &[f64], dx: &mut [f64]| {
        dx[0] = -x[0] + t.sin()
    });
    let exact = |t: f64| 1.5 * (-t).exp() + 0.5 * (t.sin() - t.cos());
    let t = grid(0.0, 0.5, 9); // output every 0.5 up to t = 4
    let mut out = vec![0.0; t.len()];
    let mut rk = Rk4::new(1).unwrap();
    let mut errs = Vec::new();
    for sub in [2, 4, 8, 16] {
        let r = rk.integrate(&sys, 0.0, &[1.0], &t, sub, &mut out).unwrap();
        assert_eq!(
            (r.status, r.n_out, r.stats.steps),
            (OdeStatus::Completed, 9, 8 * sub)
        );
        let e = t
            .iter()
            .zip(&out)
            .map(|(&ti, xi)| (xi - exact(ti)).abs())
            .fold(0.0, f64::max);
        errs.push(e);
    }
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (13.0..19.0).contains(&ratio),
            "ratio {ratio}, errors {errs:?}"
        );
    }
    assert!((rk.state()[0] - exact(4.0)).abs() < 1e-7);
}

#[test]
fn rk4_reports_non_finite_state() {
    let sys = FnSystem::new(1, |_t: f64, x: &[f64], dx: &mut [f64]| dx[0] = x[0] * x[0]);
    let mut rk = Rk4::new(1).unwrap();
    let t = grid(0.5, 0.5, 6);
    let mut out = vec![0.0; t.len()];
    let r = rk.integrate(&sys, 0.0, &[1.0], &t, 2, &mut out).unwrap();
    assert!(
        matches!(r.status, OdeStatus::NonFinite { .. }),
        "{:?}",
        r.status
    );
    assert!(r.n_out < t.len());
}

fn max_rel_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let scale = b.amax().max(1e-300);
    (a - b).amax() / scale
}

#[test]
fn expm_closed_forms() {
    // Rotation generator: exp([[0, -w], [w, 0]] t) is a rotation by w t, also far from the
    // origin (w t = 100 needs scaling and squaring).
    for wt in [0.1, 1.0, 3.0, 100.0] {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, -wt, wt, 0.0]);
        let (s, c) = f64::sin_cos(wt);
        let r = DMatrix::from_row_slice(2, 2, &[c, -s, s, c]);
        assert!(
            max_rel_diff(&expm(&a).unwrap(), &r) < 1e-13 * wt.max(1.0),
            "wt {wt}"
        );
    }
    // Nilpotent: exp(N) = I + N + N^2 / 2 for strictly upper triangular 3x3.
    let nm = DMatrix::from_row_slice(3, 3, &[0.0, 2.0, -3.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0]);
    let reference = DMatrix::identity(3, 3) + &nm + &nm * &nm * 0.5;
    assert!(max_rel_diff(&expm(&nm).unwrap(), &reference) < 1e-15);
    // Diagonal.
    let d = [-3.0, 0.5, 7.0, -40.0];
    let e = expm(&DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(
        &d,
    )))
    .unwrap();
    for i in 0..4 {
        for j in 0..4 {
            let want = if i == j { d[i].exp() } else { 0.0 };
            let err = (e[(i, j)] - want).abs();
            assert!(
                err <= 1e-14 * want.abs() + 1e-16 * 7f64.exp(),
                "({i}, {j}): {err:e}"
            );
        }
    }
    // Stiff upper triangular: exp([[a, b], [0, d]]) = [[e^a, b (e^a - e^d) / (a - d)], [0, e^d]].
    let (a, b, dd) = (-1000.0f64, 1.0, -1.0f64);
    let m = DMatrix::from_row_slice(2, 2, &[a, b, 0.0, dd]);
    let e = expm(&m).unwrap();
    let off = b * (a.exp() - dd.exp()) / (a - dd);
    // ||M|| ~ 1000 needs 8 squarings, each doubling the relative error: ~2^8 eps = 6e-14
    // (nalgebra's exp, the same algorithm, gives the same 3.1e-14).
    assert!(
        (e[(0, 1)] - off).abs() < 1e-13 * off.abs(),
        "{} vs {off}",
        e[(0, 1)]
    );
    assert!((e[(1, 1)] - dd.exp()).abs() < 1e-13 * dd.exp());
    assert!(e[(0, 0)].abs() < 1e-300);
}

#[test]
fn expm_matches_nalgebra_on_random_matrices() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for n in [1, 2, 4, 7, 12] {
        for scale in [0.05, 1.0, 8.0] {
            let a = DMatrix::from_fn(n, n, |_, _| scale * (2.0 * rng.random::<f64>() - 1.0));
            let d = max_rel_diff(&expm(&a).unwrap(), &a.clone().exp());
            assert!(d < 1e-11, "n {n} scale {scale}: {d}");
        }
    }
}

#[test]
fn zoh_of_scalar_system_and_consistency_with_expm() {
    // x' = a x + b u: Ad = e^{ah}, Bd = b (e^{ah} - 1) / a.
    let (a, b, h) = (-0.7f64, 2.0, 0.3);
    let (ad, bd) = zoh(
        &DMatrix::from_element(1, 1, a),
        &DMatrix::from_element(1, 1, b),
        h,
    )
    .unwrap();
    assert!((ad[(0, 0)] - (a * h).exp()).abs() < 1e-15);
    assert!((bd[(0, 0)] - b * ((a * h).exp() - 1.0) / a).abs() < 1e-15);
    // The paper's plant: Ad equals expm(A h).
    let (am, bm, _) = paper_plant();
    let (ad, _) = zoh(&am, &bm, 0.002).unwrap();
    assert!(max_rel_diff(&ad, &expm(&(&am * 0.002)).unwrap()) < 1e-14);
}

#[test]
fn van_loan_cost_matches_quadrature() {
    // Two states, one input, u held: compare z^T Wd z with a composite Simpson rule on the exact
    // trajectory x(t) = Ad(t) x0 + Bd(t) u.
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -0.3]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let q = DMatrix::from_row_slice(2, 2, &[2.0, 0.3, 0.3, 1.0]);
    let r = DMatrix::from_element(1, 1, 0.5);
    let h = 0.4;
    let wd = van_loan_cost(&a, &b, &q, &r, h).unwrap();
    let (x0, u) = (DMatrix::from_column_slice(2, 1, &[0.7, -1.2]), 0.9);
    let z = DMatrix::from_column_slice(3, 1, &[x0[0], x0[1], u]);
    let exact = (z.transpose() * &wd * &z)[(0, 0)];
    let integrand = |t: f64| {
        if t == 0.0 {
            return (x0.transpose() * &q * &x0)[(0, 0)] + r[(0, 0)] * u * u;
        }
        let (adt, bdt) = zoh(&a, &b, t).unwrap();
        let x = adt * &x0 + bdt * u;
        (x.transpose() * &q * &x)[(0, 0)] + r[(0, 0)] * u * u
    };
    let n = 200;
    let dt = h / n as f64;
    let simpson: f64 = (0..=n)
        .map(|i| {
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w * integrand(i as f64 * dt)
        })
        .sum::<f64>()
        * dt
        / 3.0;
    assert!(
        (exact - simpson).abs() < 1e-10 * simpson.abs(),
        "{exact} vs {simpson}"
    );
    assert!((&wd - wd.transpose()).amax() < 1e-15);
    // With Q = 0 only the input term remains: Wd = diag(0, 0, h R).
    let w0 = van_loan_cost(&a, &b, &DMatrix::zeros(2, 2), &r, h).unwrap();
    let mut want = DMatrix::zeros(3, 3);
    want[(2, 2)] = h * r[(0, 0)];
    assert!((w0 - want).amax() < 1e-15);
}
