//! Box bounds on Φ, enforced by a change of variables (as MATLAB's `fminsearchbnd` does for
//! `fminsearch`): Nelder–Mead works on an unbounded `z`, and
//!
//! ```text
//! x = lb + (ub − lb)·(sin z + 1)/2,     z = asin(2(x − lb)/(ub − lb) − 1)
//! ```
//!
//! maps every `z` into `[lb, ub]`. No penalty, no infeasible trial points, and the simplex can
//! press against a bound (where `∂x/∂z → 0`) without leaving the box. A parameter whose bounds
//! are equal is fixed.
//!
//! The default bounds ([`Bounds::default`]) contain every Table 1 row with margin:
//!
//! | parameter | bounds | why |
//! |---|---|---|
//! | q1 | ±1.0 rad | a stance leg beyond 60° (1.047) is a fall anyway |
//! | q2 | ±1.5 rad | Table 1's `step-length-0.4` starts at −0.61 |
//! | q3 | ±1.2 rad | a torso beyond 90° is a fall |
//! | q̇1, q̇2, q̇3 | ±15 rad/s | Table 1 reaches 5.8 |
//! | k1P, k2P | [0, 1500] N·m/rad | a negative proportional gain pushes the constraint away |
//! | k1D | [0, 400] N·m·s/rad | Table 1: 53–134 |
//! | k2D | [−20, 100] N·m·s/rad | Table 1's `frequency-3.7` has k2D = −0.05: slightly negative damping of the swing leg is allowed |
//! | α | ±0.8 rad | Table 1: −0.18…0.19 |

use super::objective::{Phi, N_PHI, PHI_NAMES};

/// Bounds of an entry of Φ that are no finite interval.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("bounds of {name}: [{lower}, {upper}] is not a finite interval")]
pub struct BoundsError {
    /// The entry ([`PHI_NAMES`]).
    pub name: &'static str,
    /// Its lower bound.
    pub lower: f64,
    /// Its upper bound.
    pub upper: f64,
}

/// Lower and upper bounds of every entry of Φ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Lower bounds.
    pub lower: Phi,
    /// Upper bounds.
    pub upper: Phi,
}

impl Default for Bounds {
    fn default() -> Self {
        Bounds {
            lower: [
                -1.0, -1.5, -1.2, -15.0, -15.0, -15.0, 0.0, 0.0, 0.0, -20.0, -0.8,
            ],
            upper: [
                1.0, 1.5, 1.2, 15.0, 15.0, 15.0, 1500.0, 1500.0, 400.0, 100.0, 0.8,
            ],
        }
    }
}

impl Bounds {
    /// Check `lower ≤ upper`, all finite; the error names the parameter.
    pub fn check(&self) -> Result<(), BoundsError> {
        for ((&name, &lower), &upper) in PHI_NAMES.iter().zip(&self.lower).zip(&self.upper) {
            if !(lower.is_finite() && upper.is_finite() && lower <= upper) {
                return Err(BoundsError { name, lower, upper });
            }
        }
        Ok(())
    }

    /// `x` clamped into the box.
    pub fn clamp(&self, x: &Phi) -> Phi {
        std::array::from_fn(|i| x[i].clamp(self.lower[i], self.upper[i]))
    }

    /// The entries of `x` outside the box: `(index, value)`.
    pub fn violations(&self, x: &Phi) -> Vec<(usize, f64)> {
        (0..N_PHI)
            .filter(|&i| !(self.lower[i]..=self.upper[i]).contains(&x[i]))
            .map(|i| (i, x[i]))
            .collect()
    }

    /// `x(z)`: the box point of an unbounded `z`.
    pub fn to_box(&self, z: &[f64]) -> Phi {
        std::array::from_fn(|i| {
            let (l, u) = (self.lower[i], self.upper[i]);
            (l + (u - l) * 0.5 * (z[i].sin() + 1.0)).clamp(l, u)
        })
    }

    /// `z(x)` for `x` in the box (clamped into it first), in `[−π/2, π/2]`.
    pub fn to_unbounded(&self, x: &Phi) -> Vec<f64> {
        (0..N_PHI)
            .map(|i| {
                let (l, u) = (self.lower[i], self.upper[i]);
                if u == l {
                    0.0
                } else {
                    (2.0 * (x[i].clamp(l, u) - l) / (u - l) - 1.0).asin()
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_containment() {
        let b = Bounds::default();
        b.check().unwrap();
        let x: Phi = [
            0.1, -0.3, 0.2, 1.0, -2.0, 3.0, 300.0, 200.0, 80.0, -0.05, 0.1,
        ];
        let back = b.to_box(&b.to_unbounded(&x));
        for i in 0..N_PHI {
            assert!((back[i] - x[i]).abs() < 1e-9 * (1.0 + x[i].abs()), "{i}");
        }
        let far = [1e3, -1e3, 7.0, 0.3, -5.0, 11.0, 2.0, 1.0, 0.5, -9.0, 100.0];
        let p = b.to_box(&far);
        assert!(b.violations(&p).is_empty());
    }
}
