//! The impact map's Jacobian DΔ (eqs 19–28, differentiated) against central finite
//! differences of the generated impact map, for every model.

use biped_dynamics::dynamics::{impact, impact_jacobian};
use biped_dynamics::generated::{HeavyTorso, ThreeLink};
use biped_dynamics::Model;
use nalgebra::{Matrix6, Vector3, Vector6};

/// Δ(x⁻) as one vector.
fn delta<M: Model>(x: &Vector6<f64>) -> Vector6<f64> {
    let q = Vector3::new(x[0], x[1], x[2]);
    let dq = Vector3::new(x[3], x[4], x[5]);
    let i = impact::<M>(&q, &dq).expect("regular impact");
    Vector6::new(
        i.q_plus[0],
        i.q_plus[1],
        i.q_plus[2],
        i.dq_plus[0],
        i.dq_plus[1],
        i.dq_plus[2],
    )
}

/// Central differences of Δ, step 1e-6 (truncation error ~1e-12 relative).
fn fd<M: Model>(x: &Vector6<f64>) -> Matrix6<f64> {
    let mut j = Matrix6::zeros();
    for k in 0..6 {
        let h = 1e-6;
        let mut a = *x;
        let mut b = *x;
        a[k] += h;
        b[k] -= h;
        j.set_column(k, &((delta::<M>(&a) - delta::<M>(&b)) / (2.0 * h)));
    }
    j
}

fn check<M: Model>() {
    // Pre-impact states near those of Table 1's gaits, and generic ones.
    let states = [
        [0.25, -0.29, 0.2, 0.9, -1.1, 0.1],
        [0.3, -0.3, 0.05, 1.4, 0.3, -0.4],
        [-0.4, 0.7, -0.2, -2.0, 1.5, 3.0],
        [1.1, -0.2, 0.6, 0.4, -3.0, 0.8],
    ];
    for s in states {
        let x = Vector6::from(s);
        let q = Vector3::new(x[0], x[1], x[2]);
        let dq = Vector3::new(x[3], x[4], x[5]);
        let a = impact_jacobian::<M>(&q, &dq).expect("regular impact");
        assert_eq!(a.impact, impact::<M>(&q, &dq).unwrap(), "{}", M::NAME);
        let n = fd::<M>(&x);
        let err = (a.jacobian - n).abs().max() / n.abs().max();
        assert!(err < 1e-8, "{} at {s:?}: relative error {err:e}", M::NAME);
    }
}

#[test]
fn impact_jacobian_matches_finite_differences_three_link() {
    check::<ThreeLink>();
}

#[test]
fn impact_jacobian_matches_finite_differences_heavy_torso() {
    check::<HeavyTorso>();
}
