//! A walk performs no heap allocation once its `Walk` buffers exist (records and samples are
//! pushed into reserved capacity).

use biped_dynamics::DefaultModel as M;
use biped_sim::{row, Integrator, Walk, WalkConfig, Walker};
use test_support::count_allocations;

#[global_allocator]
static GLOBAL: test_support::CountingAllocator = test_support::CountingAllocator;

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
