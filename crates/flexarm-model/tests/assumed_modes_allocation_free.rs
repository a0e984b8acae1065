//! Forward dynamics must run in a real-time loop: no heap allocation per call
//! once the workspace exists. A counting global allocator (this test binary
//! only) checks it.

use flexarm_model::assumed_modes::{
    AssumedModesData, compile, forward_dynamics, thesis_layout, thesis_sized_layout,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts this thread's allocations (tests run on parallel threads).
struct Counting;
thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn forward_dynamics_allocates_nothing() {
    for (modes, drives) in [(1, true), (4, false)] {
        let mut layout = thesis_sized_layout(modes, drives);
        layout.geometric_stiffening = true;
        let model = compile(&thesis_layout(&layout)).unwrap();
        let mut data = AssumedModesData::new(&model);
        let n = model.coordinate_count();
        let q: Vec<f64> = (0..n).map(|i| 0.1 + 0.01 * i as f64).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.2 - 0.03 * i as f64).collect();
        let tau = vec![1.0; model.joint_count()];
        let before = allocations();
        for _ in 0..10 {
            forward_dynamics(&model, &mut data, &q, &qd, &tau).unwrap();
        }
        assert_eq!(allocations(), before, "{modes} modes");
    }
}
