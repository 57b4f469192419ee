//! The largest joint-state noise (multiples of the report's σ, §3.5.1) and constant hip
//! forces the MPC controller survives for 30 steps, with the perturbation tests of
//! [`biped_control::robustness`] (every seed must complete), as JSON.
//!
//! `cargo run -p biped-control --release --example mpc_robustness [-- ROW|FILE [HORIZON_S
//! [ITERATIONS [SEEDS [BISECTIONS [time|phase]]]]]]` (default: robust-0.8, T + 0.03 s, 1, 5, 8,
//! time).

use biped_control::mpc::{MpcController, MpcSettings, DEFAULT_SUBSTEPS};
use biped_control::robustness::{limits, RobustnessSettings};
use biped_control::walking::IlqrParams;
use biped_dynamics::DefaultModel as M;
use biped_sim::WalkConfig;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let source = args.first().map_or("robust-0.8", String::as_str);
    let p = if source.ends_with(".toml") {
        IlqrParams::read(Path::new(source)).expect("parameters file")
    } else {
        IlqrParams::row(source).expect("report row")
    };
    let num = |i: usize| args.get(i).map(|s| s.parse::<f64>().expect("a number"));
    let mut s = MpcSettings::crossing(p.horizon);
    if let Some(h) = num(1) {
        s.horizon = h;
    }
    s.iterations = num(2).map_or(1, |v| v as usize);
    if let Some(i) = args.get(5) {
        s.index = i.parse().expect("time or phase");
    }
    if s.iterations > 1 {
        s.time_budget = f64::INFINITY;
    }
    let seeds = num(3).map_or(5, |v| v as u64);
    let settings = RobustnessSettings {
        seeds: (1..=seeds).collect(),
        iterations: num(4).map_or(8, |v| v as usize),
        max_scale: 1.0,
        max_force: 60.0,
        walk: WalkConfig {
            integrator: s.plant_integrator(DEFAULT_SUBSTEPS),
            ..WalkConfig::default()
        },
        ..RobustnessSettings::default()
    };
    let mut c = MpcController::<M>::new(&p, s).expect("controller");
    let t = std::time::Instant::now();
    let l = limits::<M, _>(&mut c, &p.x0(), &settings, |_| {}).expect("limits");
    let out = serde_json::json!({
        "source": source, "mpc": s, "horizon_nodes": c.horizon_nodes(),
        "robustness": settings, "limits": l, "seconds": t.elapsed().as_secs_f64(),
    });
    println!("{}", serde_json::to_string_pretty(&out).unwrap());
}
