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
        hip_force: 0.0,
        plan: None,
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
    table2_row(name).ok_or_else(|| OcpError::UnknownTable2Row(name.to_string()))
}

/// The report's parameter set of its perturbation study (§3.5.1), an iLQR gait near
/// 0.8 m/s; not a row of Table 2, named `robust-0.8` beside it.
pub static ROBUST_ROW: IlqrParams = row(
    "robust-0.8",
    [-0.275, 0.319, 0.192],
    [0.774, -0.874, 4.05],
    0.189,
    0.302,
    0.382,
);

/// Name of [`ROBUST_ROW`].
pub const ROBUST_ROW_NAME: &str = "robust-0.8";

/// The names of the report's rows: Table 2's, in its order, then [`ROBUST_ROW_NAME`].
pub const REPORT_ROW_NAMES: [&str; 7] = [
    TABLE2_NAMES[0],
    TABLE2_NAMES[1],
    TABLE2_NAMES[2],
    TABLE2_NAMES[3],
    TABLE2_NAMES[4],
    TABLE2_NAMES[5],
    ROBUST_ROW_NAME,
];

/// A report row by name: a Table 2 row ([`table2_row`]) or [`ROBUST_ROW`] (`robust-0.8`).
pub fn report_row(name: &str) -> Option<&'static IlqrParams> {
    table2_row(name).or_else(|| (name == ROBUST_ROW_NAME).then_some(&ROBUST_ROW))
}

/// [`report_row`], with an error listing every report row.
pub fn find_report_row(name: &str) -> Result<&'static IlqrParams, OcpError> {
    report_row(name).ok_or_else(|| OcpError::UnknownRow(name.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_rows_names() {
        for (r, n) in TABLE2.iter().zip(TABLE2_NAMES) {
            assert_eq!(r.name.as_deref(), Some(n));
        }
        assert_eq!(ROBUST_ROW.name.as_deref(), Some(ROBUST_ROW_NAME));
    }

    #[test]
    fn report_rows_are_table2_and_the_robustness_row() {
        for n in REPORT_ROW_NAMES {
            assert_eq!(report_row(n).and_then(|r| r.name.as_deref()), Some(n));
        }
        assert!(table2_row(ROBUST_ROW_NAME).is_none());
        assert!(find_table2_row(ROBUST_ROW_NAME).is_err());
        let r = find_report_row(ROBUST_ROW_NAME).unwrap();
        assert_eq!(
            (r.q0, r.dq0, r.alpha, r.step, r.horizon),
            (
                [-0.275, 0.319, 0.192],
                [0.774, -0.874, 4.05],
                0.189,
                0.302,
                0.382
            )
        );
        let e = find_report_row("nope").unwrap_err().to_string();
        for n in REPORT_ROW_NAMES {
            assert!(e.contains(n), "{e}");
        }
    }
}
