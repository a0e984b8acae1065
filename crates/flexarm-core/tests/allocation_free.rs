//! Controllers must run in a hard real-time loop: no heap allocation per step.
//! A counting global allocator (this test binary only) checks it.

use flexarm_core::control::pd::{PdConfig, PdController};
use flexarm_core::control::{Controller, JointReference, Measurement};
use flexarm_core::robots;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn pd_update_allocates_nothing() {
    let model = robots::thesis();
    for config in [PdConfig::thesis(), PdConfig::thesis_high()] {
        let mut pd = PdController::new(config, &model);
        let reference = JointReference {
            angles_rad: [0.7, 0.9, -0.7],
            ..Default::default()
        };
        pd.reset(&Measurement::default(), &reference);
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        let mut sum = 0.0;
        for k in 0..10_000 {
            let m = Measurement {
                time_s: k as f64 * 2e-4,
                joint_angles_rad: [0.001 * k as f64; 3],
            };
            sum += pd.update(&m, &reference)[0];
        }
        assert_eq!(
            ALLOCATIONS.load(Ordering::SeqCst),
            before,
            "PD allocated in update"
        );
        assert!(sum.is_finite());
    }
}
