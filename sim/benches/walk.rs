//! The 30-step walk of Table 1's `velocity-0.9` row with the adaptive Dormand–Prince at
//! rtol 1e-8 (atol 1e-10, and scipy's default 1e-6), without trajectory output.
//!
//! `cargo bench -p biped-sim --bench walk`

#![allow(missing_docs)] // criterion's macros generate undocumented items

use biped_dynamics::DefaultModel as M;
use biped_sim::{row, Integrator, Walk, WalkConfig, Walker};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn walk_30_steps(c: &mut Criterion) {
    let p = row("velocity-0.9").expect("row").params();
    let x0 = p.x0();
    for (name, atol) in [
        ("walk_30_steps_atol_1e-10", 1e-10),
        ("walk_30_steps_atol_1e-6", 1e-6),
    ] {
        let cfg = WalkConfig {
            integrator: Integrator::Dopri { rtol: 1e-8, atol },
            ..WalkConfig::default()
        };
        let walker = Walker::<M>::new(cfg).expect("config");
        let mut walk = Walk::with_capacity(&cfg);
        c.bench_function(name, |b| {
            b.iter(|| {
                let mut ctrl = p.controller.build();
                walker.run_into(black_box(&x0), &mut ctrl, &mut walk);
                black_box(walk.t_end)
            })
        });
        assert!(walk.outcome.is_completed());
    }
}

criterion_group!(benches, walk_30_steps);
criterion_main!(benches);
