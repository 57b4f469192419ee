//! Rough timing of the 30-step walk of `velocity-0.9` (dopri, rtol 1e-8), no output sampling.
//!
//! `cargo run -p biped-sim --release --example walk_timing [atol]`

use std::hint::black_box;
use std::time::Instant;

use biped_dynamics::DefaultModel;
use biped_sim::{row, Integrator, Walk, WalkConfig, Walker};

fn main() {
    let atol: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(1e-10);
    let p = row("velocity-0.9").unwrap().params();
    let cfg = WalkConfig {
        integrator: Integrator::Dopri { rtol: 1e-8, atol },
        ..WalkConfig::default()
    };
    let walker = Walker::<DefaultModel>::new(cfg).unwrap();
    let mut w = Walk::with_capacity(&cfg);
    let x0 = p.x0();
    let mut samples = Vec::new();
    for _ in 0..21 {
        let start = Instant::now();
        let reps = 50;
        for _ in 0..reps {
            let mut c = p.controller.build();
            walker.run_into(black_box(&x0), &mut c, &mut w);
        }
        samples.push(start.elapsed().as_secs_f64() / reps as f64);
    }
    samples.sort_by(f64::total_cmp);
    {
        // Latency of one evaluation (each input depends on the previous output) and
        // throughput (independent inputs), of the library's and the walker's forward dynamics.
        use biped_dynamics::dynamics::forward_dynamics;
        use biped_sim::walk::swing_dynamics;
        use nalgebra::{Vector2, Vector3};
        type Fd = fn(&Vector3<f64>, &Vector3<f64>, &Vector2<f64>) -> Vector3<f64>;
        let fds: [(&str, Fd); 2] = [
            ("forward_dynamics (LDLT)", forward_dynamics::<DefaultModel>),
            ("swing_dynamics (adjugate)", swing_dynamics::<DefaultModel>),
        ];
        for (name, fd) in fds {
            let (mut lat, mut thr) = (f64::INFINITY, f64::INFINITY);
            let u = Vector2::new(3.0, 4.0);
            for _ in 0..21 {
                let n = 50_000;
                let start = Instant::now();
                let mut q = Vector3::new(-0.3, 0.3, 0.1);
                let dq = Vector3::new(1.0, -1.0, 2.0);
                for _ in 0..n {
                    q += fd(&q, &dq, &u) * 1e-9;
                }
                black_box(q);
                lat = lat.min(start.elapsed().as_secs_f64() / n as f64);
                let start = Instant::now();
                let mut acc = Vector3::zeros();
                for i in 0..n {
                    let q = Vector3::new(-0.3 + i as f64 * 1e-6, 0.3, 0.1);
                    acc += fd(black_box(&q), &dq, &u);
                }
                black_box(acc);
                thr = thr.min(start.elapsed().as_secs_f64() / n as f64);
            }
            println!(
                "{name}: latency {:.1} ns, throughput {:.1} ns (min of 21)",
                lat * 1e9,
                thr * 1e9
            );
        }
    }
    let med = samples[samples.len() / 2];
    println!(
        "{} in {:.3} ms median ({:.3} min), {} rhs, {} steps, {} rejected, {} event evals; {:.1} ns/rhs; realtime x{:.0}",
        w.outcome, med * 1e3, samples[0] * 1e3, w.stats.n_rhs, w.stats.n_accepted, w.stats.n_rejected,
        w.stats.n_event_evals, med * 1e9 / w.stats.n_rhs as f64, w.t_end / med
    );
}

#[allow(dead_code)]
fn fd_timing() {}
