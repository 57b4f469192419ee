//! `biped`: the command-line tool of the three-link biped.

mod args;
mod cmd;
mod output;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "biped", version, about = "Three-link planar biped: dynamics, walking, tuning and optimal control")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate M, C, G, B, q̈, energies and points at a state.
    Eval(cmd::eval::Args),
    /// Apply the impact map at a state, or sweep the report's §2.3 question 3.
    Impact(cmd::impact::Args),
    /// Benchmarks with JSON output.
    Bench(cmd::bench::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eval(a) => cmd::eval::run(a),
        Command::Impact(a) => cmd::impact::run(a),
        Command::Bench(a) => cmd::bench::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
