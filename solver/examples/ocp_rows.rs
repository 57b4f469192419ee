//! Solves every Table 2 row (or the one named on the command line) from the stated guess.
//!
//! `cargo run -p biped-solver --release --example ocp_rows [-- ROW]`

use biped_solver::ocp::{BipedOcp, TABLE2};

fn main() {
    let only = std::env::args().nth(1);
    for row in TABLE2
        .iter()
        .filter(|r| only.as_deref().is_none_or(|a| a == r.name))
    {
        let mut ocp: BipedOcp = BipedOcp::from_row(row.name).unwrap();
        let r = ocp.solve();
        println!(
            "{:>10}: N {} {:?} it {} cost {:.5} foot ({:.4}, {:.4}) max|u| {:.2} {:.2} ms",
            row.name,
            ocp.nodes(),
            r.summary.status,
            r.summary.iterations,
            r.summary.cost,
            r.foot_landing[0],
            r.foot_landing[1],
            r.max_torque,
            r.solve_time.as_secs_f64() * 1e3
        );
    }
}
