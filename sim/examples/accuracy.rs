//! Impact times, post-impact states and step work of several integrator settings against a
//! tight dopri run (rtol 1e-10, atol 1e-12), for every Table 1 row.
//!
//! `cargo run -p biped-sim --release --example accuracy` — or, per step for one row and one
//! RK4 step: `… --example accuracy -- frequency-3.7 0.001`.

use biped_dynamics::DefaultModel;
use biped_sim::{row, walk, Integrator, Row, Walk, WalkConfig, TABLE_1};

fn run(i: Integrator, r: &Row) -> Walk {
    let p = r.params();
    let cfg = WalkConfig {
        integrator: i,
        ..WalkConfig::default()
    };
    walk::<DefaultModel, _>(cfg, &p.x0(), &mut p.controller.build()).expect("valid")
}

fn max_diff(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    (0..6).map(|j| (a[j] - b[j]).abs()).fold(0.0, f64::max)
}

fn main() {
    let tight = Integrator::Dopri {
        rtol: 1e-10,
        atol: 1e-12,
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let [name, dt] = args.as_slice() {
        let r = row(name).expect("a Table 1 row");
        let dt: f64 = dt.parse().expect("a step");
        let (w, t) = (run(Integrator::Rk4 { dt }, r), run(tight, r));
        for (a, b) in w.steps.iter().zip(&t.steps) {
            println!(
                "step {:>2}: T {:.6} vs {:.6}, L {:.6} vs {:.6}, |dx+| {:.2e}",
                a.step,
                a.duration,
                b.duration,
                a.length,
                b.length,
                max_diff(&a.x_plus, &b.x_plus)
            );
        }
        return;
    }
    for r in &TABLE_1 {
        let t = run(tight, r);
        for i in [
            Integrator::Dopri {
                rtol: 1e-8,
                atol: 1e-10,
            },
            Integrator::Dopri {
                rtol: 1e-8,
                atol: 1e-6,
            },
            Integrator::Rk4 { dt: 1e-3 },
            Integrator::Rk4 { dt: 5e-4 },
            Integrator::SemiImplicit { dt: 1e-4 },
            Integrator::Euler { dt: 1e-4 },
        ] {
            let w = run(i, r);
            let (mut dt, mut dx, mut dw) = (0.0f64, 0.0f64, 0.0f64);
            for (a, b) in w.steps.iter().zip(&t.steps) {
                dt = dt.max((a.t_start + a.duration - b.t_start - b.duration).abs());
                dx = dx.max(max_diff(&a.x_plus, &b.x_plus));
                dw = dw.max((a.work - b.work).abs());
            }
            println!(
                "{:<17} {:<32} steps {:>2}/{:>2}  max|dt_impact| {:.2e}  max|dx+| {:.2e}  max|dwork| {:.2e}",
                r.name,
                i.describe(),
                w.steps.len(),
                t.steps.len(),
                dt,
                dx,
                dw
            );
        }
    }
}
