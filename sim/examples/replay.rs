//! Replay every row of Table 1 and print the steady metrics.
//!
//! `cargo run -p biped-sim --release --example replay`

use biped_dynamics::DefaultModel;
use biped_sim::{walk, Integrator, Metrics, WalkConfig, TABLE_1};

fn main() {
    let rtol: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(1e-8);
    let atol: f64 = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(1e-10);
    for row in &TABLE_1 {
        let p = row.params();
        let cfg = WalkConfig {
            integrator: Integrator::Dopri { rtol, atol },
            ..WalkConfig::default()
        };
        let w = walk::<DefaultModel, _>(cfg, &p.x0(), &mut p.controller.build()).unwrap();
        let m = Metrics::of(&w);
        println!(
            "{:<18} {:<40} steps {:>2}  v {:.4}  f {:.4}  L {:.4}  T {:.4}  CoT {:.1} (steady {:.1})  rhs {}",
            row.name,
            w.outcome.to_string(),
            m.steps_walked,
            m.steady.velocity,
            m.steady.frequency,
            m.steady.step_length,
            m.steady.step_time,
            m.cot,
            m.steady.cot,
            w.stats.n_rhs
        );
    }
}
