//! Stability of an iLQR limit cycle: finite-difference Jacobian of the step map at several
//! steps, its eigenvalues, and the residual of a walk started off the cycle.
//!
//! `cargo run -p biped-control --release --example cycle_stability -- FILE`

use biped_control::walking::{IlqrController, IlqrParams, ImpactPolicy};
use biped_dynamics::DefaultModel as M;
use biped_sim::{WalkConfig, Walker};
use nalgebra::{Matrix6, Vector6};

fn main() {
    let path = std::env::args().nth(1).expect("an iLQR parameters file");
    let p = IlqrParams::read(std::path::Path::new(&path)).expect("readable");
    let mut c = IlqrController::<M>::new(&p, ImpactPolicy::Hold).unwrap();
    let x0 = p.x0();
    let one = Walker::<M>::new(WalkConfig {
        steps: 1,
        ..WalkConfig::default()
    })
    .unwrap();
    let step = |c: &mut IlqrController<M>, x: &Vector6<f64>| -> Vector6<f64> {
        let w = one.run(x, c);
        Vector6::from(w.steps[0].x_plus)
    };
    let x1 = step(&mut c, &x0);
    println!("||P(x0) - x0|| = {:.3e}", (x1 - x0).norm());
    for h in [1e-7, 1e-6, 1e-5, 1e-4, 1e-3] {
        let mut j = Matrix6::zeros();
        for k in 0..6 {
            let mut y = x0;
            y[k] += h;
            j.set_column(k, &((step(&mut c, &y) - x1) / h));
        }
        let mut ev: Vec<f64> = j.complex_eigenvalues().iter().map(|l| l.norm()).collect();
        ev.sort_by(|a, b| b.total_cmp(a));
        println!(
            "h = {h:.0e}: |λ| = {:?}",
            ev.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>()
        );
    }
    for d in [1e-4, 1e-3] {
        let walker = Walker::<M>::new(WalkConfig {
            steps: 30,
            ..WalkConfig::default()
        })
        .unwrap();
        let y = x0 + Vector6::new(d, -d, d, 10.0 * d, -10.0 * d, 10.0 * d);
        let w = walker.run(&y, &mut c);
        let r: Vec<String> = w
            .steps
            .iter()
            .step_by(3)
            .map(|s| format!("{:.1e}", (Vector6::from(s.x_plus) - x0).norm()))
            .collect();
        println!(
            "start off by {d:.0e}: {} ; residual every 3rd step {r:?}",
            w.outcome
        );
    }
}
