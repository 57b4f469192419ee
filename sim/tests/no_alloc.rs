//! A walk performs no heap allocation once its `Walk` buffers exist (records and samples are
//! pushed into reserved capacity).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use biped_dynamics::DefaultModel as M;
use biped_sim::{row, Integrator, Walk, WalkConfig, Walker};

struct Counting;

thread_local! {
    static ENABLED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ENABLED.with(|e| e.get()) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ENABLED.with(|e| e.get()) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count_allocations<F: FnOnce()>(f: F) -> usize {
    COUNT.with(|c| c.set(0));
    ENABLED.with(|e| e.set(true));
    f();
    ENABLED.with(|e| e.set(false));
    COUNT.with(|c| c.get())
}

#[test]
fn walking_does_not_allocate() {
    let p = row("velocity-0.9").unwrap().params();
    let integrators = [
        Integrator::default(),
        Integrator::Rk4 { dt: 1e-3 },
        Integrator::SemiImplicit { dt: 1e-4 },
        Integrator::Euler { dt: 1e-4 },
    ];
    for integrator in integrators {
        for output_period in [None, Some(0.005)] {
            let cfg = WalkConfig {
                integrator,
                output_period,
                ..WalkConfig::default()
            };
            let walker = Walker::<M>::new(cfg).unwrap();
            let mut walk = Walk::with_capacity(&cfg);
            let n = count_allocations(|| {
                walker.run_into(&p.x0(), &mut p.controller.build(), &mut walk);
            });
            assert_eq!(
                n,
                0,
                "{} with output {output_period:?}",
                integrator.describe()
            );
            assert!(!walk.steps.is_empty());
        }
    }
}
