//! Criterion benchmarks of the generated dynamics, from joint values (trigonometry included),
//! over varying states. `biped bench dynamics --json` measures the same in one command.

#![allow(missing_docs)] // criterion's macros generate undocumented items

use biped_dynamics::dynamics::{forward_dynamics, forward_dynamics_jacobian};
use biped_dynamics::{DefaultModel as M, Model, Trig};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::{Vector2, Vector3};
use std::hint::black_box;

fn states() -> Vec<(Vector3<f64>, Vector3<f64>, Vector2<f64>)> {
    let mut seed = 7u64;
    let mut r = |lo: f64, hi: f64| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    (0..256)
        .map(|_| {
            (
                Vector3::new(r(-0.6, 0.6), r(-0.6, 0.6), r(-0.4, 0.6)),
                Vector3::new(r(-3.0, 3.0), r(-3.0, 3.0), r(-6.0, 6.0)),
                Vector2::new(r(-30.0, 30.0), r(-30.0, 30.0)),
            )
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let xs = states();
    let mut g = c.benchmark_group("dynamics");
    g.throughput(Throughput::Elements(xs.len() as u64));
    g.bench_function("mass_matrix", |b| {
        b.iter(|| {
            xs.iter()
                .map(|(q, _, _)| M::mass_matrix(&Trig::new(black_box(q)))[(0, 1)])
                .sum::<f64>()
        })
    });
    g.bench_function("coriolis", |b| {
        b.iter(|| {
            xs.iter()
                .map(|(q, dq, _)| M::coriolis(&Trig::new(black_box(q)), dq)[(0, 1)])
                .sum::<f64>()
        })
    });
    g.bench_function("gravity", |b| {
        b.iter(|| {
            xs.iter()
                .map(|(q, _, _)| M::gravity(&Trig::new(black_box(q)))[0])
                .sum::<f64>()
        })
    });
    g.bench_function("forward_dynamics", |b| {
        b.iter(|| {
            xs.iter()
                .map(|(q, dq, u)| forward_dynamics::<M>(black_box(q), dq, u)[0])
                .sum::<f64>()
        })
    });
    g.bench_function("forward_dynamics_jacobian", |b| {
        b.iter(|| {
            xs.iter()
                .map(|(q, dq, u)| {
                    forward_dynamics_jacobian::<M>(black_box(q), dq, u).ddq_dx[(0, 0)]
                })
                .sum::<f64>()
        })
    });
    g.bench_function("trig_vector", |b| {
        b.iter(|| {
            xs.iter()
                .map(|(q, _, _)| Trig::new(black_box(q)).s[1])
                .sum::<f64>()
        })
    });
    g.bench_function("trig_libm", |b| {
        b.iter(|| {
            xs.iter()
                .map(|(q, _, _)| Trig::scalar(black_box(q)).s[1])
                .sum::<f64>()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
