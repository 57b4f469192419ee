//! `biped bench …`: timings as JSON, medians over repeated measured loops.

pub mod dynamics;
pub mod gait;
pub mod mpc;
pub mod ocp;
pub mod walk;

use anyhow::Result;
use std::hint::black_box;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand)]
enum What {
    /// ns per call of M, C, G, forward dynamics and its Jacobians.
    Dynamics(dynamics::Args),
    /// Cold solves of the report's OCP: median ms, ms per iteration and the profile split.
    Ocp(ocp::Args),
    /// MPC ticks over a 30-step walk at 1 kHz: p50/p99/max solve ms, iterations, nodes, walk time.
    Mpc(mpc::Args),
    /// The 30-step walk of Table 1's velocity-0.9 row (dopri, rtol 1e-8): ms and real-time factor.
    Walk(walk::Args),
    /// Gait design for one velocity by each method side by side: tune (direct, Nelder–Mead),
    /// gait, and ilqr-tune with --ilqr-tune: ms, target error, ρ, CoT.
    Gait(gait::Args),
}

pub fn run(a: Args) -> Result<()> {
    match a.what {
        What::Dynamics(a) => dynamics::run(a),
        What::Ocp(a) => ocp::run(a),
        What::Mpc(a) => mpc::run(a),
        What::Walk(a) => walk::run(a),
        What::Gait(a) => gait::run(a),
    }
}

/// Median over `rounds` of the time per call of `f` over all `inputs`, in nanoseconds.
pub fn median_ns<T, R>(rounds: usize, inputs: &[T], mut f: impl FnMut(&T) -> R) -> f64 {
    let mut samples: Vec<f64> = (0..rounds)
        .map(|_| {
            let t = Instant::now();
            for x in inputs {
                black_box(f(black_box(x)));
            }
            t.elapsed().as_nanos() as f64 / inputs.len() as f64
        })
        .collect();
    samples.sort_by(f64::total_cmp);
    samples[samples.len() / 2]
}

/// Deterministic pseudo-random numbers in [lo, hi) (SplitMix64), for benchmark inputs.
pub fn uniform(seed: &mut u64, lo: f64, hi: f64) -> f64 {
    *seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *seed;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
}
