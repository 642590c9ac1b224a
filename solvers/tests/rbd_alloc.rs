//! Zero-allocation check: once a `Workspace` is built, `aba`, `forward_dynamics`, `rnea`,
//! `gravity_torque` and `crba` do not touch the heap. Counting allocator as in `ode_alloc.rs`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nalgebra::DMatrix;
use solvers::rbd::{Workspace, aba, crba, forward_dynamics, gravity_torque, rnea};

#[path = "common/ur5.rs"]
mod common_ur5;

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

#[test]
fn dynamics_kernels_do_not_allocate() {
    let model = common_ur5::ur5();
    let n = model.nv();
    let mut ws = Workspace::new(n);
    let mut m = DMatrix::zeros(n, n);
    let q = [0.1, -0.7, 1.2, 0.3, -0.4, 0.9];
    let v = [0.5, -0.2, 0.1, 0.3, 0.0, -0.6];
    let tau = [1.0, 20.0, 5.0, 0.5, 0.1, 0.0];
    let mut out = [0.0; 6];
    let before = ALLOCS.with(Cell::get);
    for _ in 0..10 {
        aba(&model, &mut ws, &q, &v, &tau, &mut out);
        forward_dynamics(&model, &mut ws, &q, &v, &tau, &mut out);
        rnea(&model, &mut ws, &q, &v, &tau, &mut out);
        gravity_torque(&model, &mut ws, &q, &mut out);
        crba(&model, &mut ws, &q, &mut m);
    }
    assert_eq!(ALLOCS.with(Cell::get) - before, 0);
    assert!(out.iter().all(|x| x.is_finite()));
}
