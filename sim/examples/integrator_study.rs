//! Report §2.5 integrator study: prints the table and, given a directory, writes the phase
//! portraits there.
//!
//! `cargo run -p biped-sim --release --example integrator_study -- [OUT_DIR]`

fn main() {
    let out = std::env::args_os().nth(1).map(std::path::PathBuf::from);
    match biped_sim::study::integrator_study(out.as_deref()) {
        Ok(report) => print!("{report}"),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
