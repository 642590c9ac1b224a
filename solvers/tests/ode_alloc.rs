//! Zero-allocation check: after `new`, `Dopri5::integrate` (with events and breakpoints),
//! `Rk4::integrate` and `DiscreteLti::simulate` do not touch the heap.
//!
//! A counting global allocator counts allocations made by the current thread only, so the test
//! harness's own threads do not disturb the count. This binary holds a single test.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nalgebra::DMatrix;
use solvers::ode::{DiscreteLti, Dopri5, Dopri5Settings, FnEvents, FnSystem, OdeStatus, Rk4};

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only adds a thread-local counter (const-initialised,
// so touching it does not allocate).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCS.with(Cell::get);
    f();
    ALLOCS.with(Cell::get) - before
}

#[test]
fn integrators_do_not_allocate_after_new() {
    // Nonlinear pendulum on a cart-like 4-state system with a force pulse (breakpoints) and
    // travel limits (events) that fire part-way.
    let sys = FnSystem::new(4, |t: f64, x: &[f64], dx: &mut [f64]| {
        let f = if (0.5..0.7).contains(&t) { 3.0 } else { 0.0 };
        dx[0] = x[1];
        dx[1] = f - 0.3 * x[1];
        dx[2] = x[3];
        dx[3] = -9.81 / 0.42 * x[2].sin() - 0.1 * x[3];
    });
    let limits = FnEvents::new(2, |_t: f64, x: &[f64], g: &mut [f64]| {
        g[0] = 0.35 - x[0];
        g[1] = 0.35 + x[0];
    });
    let t_out: Vec<f64> = (0..=2000).map(|i| 0.002 * i as f64).collect();
    let mut out = vec![0.0; 4 * t_out.len()];
    let x0 = [0.0, 0.0, 0.2, 0.0];
    let breakpoints = [0.5, 0.7];
    let mut dopri = Dopri5::new(4, Dopri5Settings::default()).unwrap();
    let mut rk = Rk4::new(4).unwrap();
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -0.4]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let lti = DiscreteLti::from_continuous(&a, &b, 0.002).unwrap();
    let mut traj = vec![0.0; 2 * 2001];

    let mut status = None;
    let n = allocations_in(|| {
        let r = dopri
            .integrate(&sys, 0.0, &x0, &t_out, &mut out, &limits, &breakpoints)
            .unwrap();
        status = Some(r.status);
    });
    assert_eq!(n, 0, "Dopri5::integrate allocated {n} times");
    assert!(
        matches!(status, Some(OdeStatus::Event { index: 0, .. })),
        "{status:?}"
    );
    let n = allocations_in(|| {
        let r = rk.integrate(&sys, 0.0, &x0, &t_out, 2, &mut out).unwrap();
        status = Some(r.status);
    });
    assert_eq!(n, 0, "Rk4::integrate allocated {n} times");
    assert_eq!(status, Some(OdeStatus::Completed));
    let n = allocations_in(|| {
        lti.simulate(
            &[1.0, 0.0],
            2000,
            |_, x, u| u[0] = -0.5 * x[0] - 0.2 * x[1],
            &mut traj,
        )
        .unwrap();
    });
    assert_eq!(n, 0, "DiscreteLti::simulate allocated {n} times");
    // The counter works: an allocation is seen.
    let n = allocations_in(|| drop(std::hint::black_box(vec![1u8; 16])));
    assert_eq!(n, 1);
}
