//! One module per subcommand.

pub mod bench;
pub mod eval;
pub mod ilqr;
pub mod impact;
pub mod ocp;
pub mod robustness;
pub mod integrators;
pub mod tune;
pub mod walk;
