//! The report's Table 2 ("Parameters for ILQR controller"): each row is the iLQR
//! controller's parameters `Φ` ([`IlqrParams`]), named by criterion and value.

use std::borrow::Cow;

use super::params::OcpError;
use crate::walking::IlqrParams;

/// A row: `Φ = (q0, q̇0, α, x*_swf,T, T)` with its name (criterion and value, as in
/// `vel-0.877`).
const fn row(
    name: &'static str,
    q0: [f64; 3],
    dq0: [f64; 3],
    alpha: f64,
    step: f64,
    horizon: f64,
) -> IlqrParams {
    IlqrParams {
        name: Some(Cow::Borrowed(name)),
        description: None,
        q0,
        dq0,
        alpha,
        step,
        horizon,
        steps: None,
        impact: None,
        interpolation: None,
    }
}

/// The report's Table 2, in its order.
pub static TABLE2: [IlqrParams; 6] = [
    row(
        "vel-0.31",
        [-0.17, 0.27, 0.05],
        [1.8, 0.99, 0.02],
        0.05,
        0.25,
        0.268,
    ),
    row(
        "vel-0.877",
        [-0.34, 0.39, 0.35],
        [0.78, -1.45, 5.44],
        0.34,
        0.36,
        0.421,
    ),
    row(
        "freq-1.7",
        [-0.28, 0.36, 0.05],
        [0.79, -0.52, 2.65],
        0.05,
        0.29,
        0.613,
    ),
    row(
        "freq-3.65",
        [-0.17, 0.27, 0.05],
        [1.84, 0.99, 0.02],
        0.05,
        0.25,
        0.268,
    ),
    row(
        "step-0.117",
        [-0.17, 0.27, 0.05],
        [1.84, 0.99, 0.02],
        0.05,
        0.25,
        0.268,
    ),
    row(
        "step-0.372",
        [-0.34, 0.39, 0.35],
        [0.79, -1.45, 5.44],
        0.34,
        0.36,
        0.421,
    ),
];

/// The names of Table 2's rows, in its order.
pub const TABLE2_NAMES: [&str; 6] = [
    "vel-0.31",
    "vel-0.877",
    "freq-1.7",
    "freq-3.65",
    "step-0.117",
    "step-0.372",
];

/// Name of the report's own row ("Vel 0.877").
pub const REPORT_ROW: &str = "vel-0.877";

/// A Table 2 row by name (`vel-0.31`, `vel-0.877`, `freq-1.7`, `freq-3.65`, `step-0.117`,
/// `step-0.372`).
pub fn table2_row(name: &str) -> Option<&'static IlqrParams> {
    TABLE2_NAMES
        .iter()
        .position(|n| *n == name)
        .map(|i| &TABLE2[i])
}

/// [`table2_row`], with an error listing the rows.
pub fn find_table2_row(name: &str) -> Result<&'static IlqrParams, OcpError> {
    table2_row(name).ok_or_else(|| {
        OcpError(format!(
            "unknown Table 2 row `{name}` (rows: {})",
            TABLE2_NAMES.join(", ")
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_rows_names() {
        for (r, n) in TABLE2.iter().zip(TABLE2_NAMES) {
            assert_eq!(r.name.as_deref(), Some(n));
        }
    }
}
