//! The generated dynamics against an independent derivation, finite differences and physics.

mod common;

use biped_dynamics::dynamics::{
    forward_dynamics, forward_dynamics_jacobian, impact, kinetic_energy, potential_energy,
};
use biped_dynamics::generated::{HeavyTorso, ThreeLink};
use biped_dynamics::{ldlt::Ldlt3, Model, Trig};
use common::{rel_err, Reference};
use nalgebra::{Matrix3, SMatrix, Vector2, Vector3};
use proptest::prelude::*;

fn state() -> impl Strategy<Value = (Vector3<f64>, Vector3<f64>, Vector2<f64>)> {
    let a = -3.2..3.2f64;
    let v = -8.0..8.0f64;
    let u = -30.0..30.0f64;
    (
        (a.clone(), a.clone(), a),
        (v.clone(), v.clone(), v),
        (u.clone(), u),
    )
        .prop_map(|(q, dq, u)| {
            (
                Vector3::new(q.0, q.1, q.2),
                Vector3::new(dq.0, dq.1, dq.2),
                Vector2::new(u.0, u.1),
            )
        })
}

fn reference_of<M: Model>() -> Reference {
    Reference::new(M::PARAMS)
}

/// Central differences of `f` at `x` along each coordinate.
fn central<const N: usize, const R: usize>(
    x: &SMatrix<f64, N, 1>,
    f: impl Fn(&SMatrix<f64, N, 1>) -> SMatrix<f64, R, 1>,
) -> SMatrix<f64, R, N> {
    let mut j = SMatrix::<f64, R, N>::zeros();
    for k in 0..N {
        let h = 1e-6 * x[k].abs().max(1.0);
        let (mut a, mut b) = (*x, *x);
        a[k] += h;
        b[k] -= h;
        j.set_column(k, &((f(&a) - f(&b)) / (2.0 * h)));
    }
    j
}

fn check_against_reference<M: Model>(q: &Vector3<f64>, dq: &Vector3<f64>, u: &Vector2<f64>) {
    let r = reference_of::<M>();
    let tr = Trig::new(q);
    assert!(rel_err(&M::mass_matrix(&tr), &r.mass(q)) < 1e-9);
    assert!(rel_err(&M::coriolis(&tr, dq), &r.coriolis(q, dq)) < 1e-9);
    assert!(rel_err(&M::gravity(&tr), &r.gravity(q)) < 1e-9);
    let (m, h) = M::mass_and_bias(&tr, dq);
    assert!(rel_err(&m, &r.mass(q)) < 1e-9);
    assert!(rel_err(&h, &(r.coriolis(q, dq) * dq + r.gravity(q))) < 1e-9);
    assert!(rel_err(&M::bias(&tr, dq), &h) < 1e-12);
    assert!(rel_err(&forward_dynamics::<M>(q, dq, u), &r.ddq(q, dq, u)) < 1e-9);
    let (am, ap) = r.impact_matrices(q);
    assert!(rel_err(&M::impact_minus(&tr), &am) < 1e-9);
    assert!(rel_err(&M::impact_plus(&tr.relabelled()), &ap) < 1e-9);
    let pts = M::points(&tr);
    let jac = M::point_jacobians(&tr);
    for i in 0..6 {
        assert!(rel_err(&pts[i], &r.point(i, q)) < 1e-12, "point {i}");
        assert!(rel_err(&jac[i], &r.jacobian(i, q)) < 1e-12, "jacobian {i}");
    }
    assert!(rel_err(&M::swing_foot(&tr), &r.point(5, q)) < 1e-12);
    assert!(rel_err(&M::swing_foot_jacobian(&tr), &r.jacobian(5, q)) < 1e-12);
    let t = M::kinetic_energy(&tr, dq);
    assert!((t - r.kinetic(q, dq)).abs() < 1e-9 * t.abs().max(1.0));
    let v = M::potential_energy(&tr);
    assert!((v - r.potential(q)).abs() < 1e-9 * v.abs().max(1.0));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn agrees_with_independent_derivation((q, dq, u) in state()) {
        check_against_reference::<ThreeLink>(&q, &dq, &u);
        check_against_reference::<HeavyTorso>(&q, &dq, &u);
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite((q, _dq, _u) in state()) {
        let m = ThreeLink::mass_matrix(&Trig::new(&q));
        prop_assert_eq!(m, m.transpose());
        let eig = m.symmetric_eigenvalues();
        prop_assert!(eig.min() > 0.0, "eigenvalues {}", eig);
        prop_assert!(Ldlt3::new(&m).is_some());
    }

    #[test]
    fn mdot_minus_two_c_is_skew_symmetric((q, dq, _u) in state()) {
        let h = 1e-6;
        let mdot = (ThreeLink::mass_matrix(&Trig::new(&(q + h * dq)))
            - ThreeLink::mass_matrix(&Trig::new(&(q - h * dq)))) / (2.0 * h);
        let n = mdot - 2.0 * ThreeLink::coriolis(&Trig::new(&q), &dq);
        let skew = n + n.transpose();
        prop_assert!(skew.abs().max() < 1e-6 * mdot.abs().max().max(1.0), "N + Nᵀ = {}", skew);
    }

    #[test]
    fn forward_dynamics_jacobians_match_central_differences((q, dq, u) in state()) {
        let j = forward_dynamics_jacobian::<ThreeLink>(&q, &dq, &u);
        prop_assert!(rel_err(&j.ddq, &forward_dynamics::<ThreeLink>(&q, &dq, &u)) < 1e-12);
        let x = SMatrix::<f64, 6, 1>::from_iterator(q.iter().chain(dq.iter()).copied());
        let fx = central(&x, |x| {
            forward_dynamics::<ThreeLink>(&x.fixed_rows::<3>(0).into(), &x.fixed_rows::<3>(3).into(), &u)
        });
        let fu = central(&u, |u| forward_dynamics::<ThreeLink>(&q, &dq, u));
        let scale = fx.abs().max().max(1.0);
        prop_assert!((j.ddq_dx - fx).abs().max() < 1e-6 * scale, "{} vs {}", j.ddq_dx, fx);
        prop_assert!((j.ddq_du - fu).abs().max() < 1e-6 * fu.abs().max().max(1.0));
    }

    #[test]
    fn inverse_dynamics_partials_match_central_differences((q, dq, u) in state()) {
        let ddq = Vector3::new(u[0], u[1], u[0] - u[1]);
        let id = |q: &Vector3<f64>, dq: &Vector3<f64>| {
            let tr = Trig::new(q);
            ThreeLink::mass_matrix(&tr) * ddq + ThreeLink::bias(&tr, dq)
        };
        let (aq, adq) = ThreeLink::inverse_dynamics_partials(&Trig::new(&q), &dq, &ddq);
        let fq = central(&q, |q| id(q, &dq));
        let fdq = central(&dq, |dq| id(&q, dq));
        prop_assert!((aq - fq).abs().max() < 1e-6 * fq.abs().max().max(1.0));
        prop_assert!((adq - fdq).abs().max() < 1e-6 * fdq.abs().max().max(1.0));
    }

    #[test]
    fn swing_foot_derivatives_match_central_differences((q, _dq, _u) in state()) {
        let tr = Trig::new(&q);
        let fj = central(&q, |q| ThreeLink::swing_foot(&Trig::new(q)));
        prop_assert!((ThreeLink::swing_foot_jacobian(&tr) - fj).abs().max() < 1e-8);
        let hess = ThreeLink::swing_foot_hessian(&tr);
        for (a, h) in hess.iter().enumerate() {
            let fh = central(&q, |q| {
                ThreeLink::swing_foot_jacobian(&Trig::new(q)).row(a).transpose()
            });
            prop_assert!((h - fh).abs().max() < 1e-8, "axis {}: {} vs {}", a, h, fh);
        }
    }

    #[test]
    fn low_latency_forward_dynamics_agrees((q, dq, u) in state()) {
        let a = biped_dynamics::dynamics::forward_dynamics_low_latency::<ThreeLink>(&q, &dq, &u);
        prop_assert!(rel_err(&a, &forward_dynamics::<ThreeLink>(&q, &dq, &u)) < 1e-11);
    }

    #[test]
    fn ldlt_solves_like_lu((q, dq, _u) in state()) {
        let m = ThreeLink::mass_matrix(&Trig::new(&q));
        let x = Ldlt3::new(&m).unwrap().solve(&dq);
        prop_assert!(rel_err(&x, &m.lu().solve(&dq).unwrap()) < 1e-12);
    }
}

#[test]
fn impact_loses_the_reports_27_92_percent() {
    use std::f64::consts::PI;
    let q = Vector3::new(PI / 6.0, -PI / 6.0, PI / 10.0);
    let dq = Vector3::new(1.0, 0.2, 0.0);
    let i = impact::<ThreeLink>(&q, &dq).unwrap();
    let before = kinetic_energy::<ThreeLink>(&q, &dq);
    let after = kinetic_energy::<ThreeLink>(&i.q_plus, &i.dq_plus);
    let loss = 100.0 * (1.0 - after / before);
    assert!((loss - 27.92).abs() < 0.005, "loss {loss}");
    assert_eq!(i.q_plus, Vector3::new(-PI / 6.0, PI / 6.0, PI / 10.0));
    // Both feet are on the ground, so the relabelling moves no mass vertically.
    let (vb, va) = (
        potential_energy::<ThreeLink>(&q),
        potential_energy::<ThreeLink>(&i.q_plus),
    );
    assert!((vb - va).abs() < 1e-12, "{vb} vs {va}");
    // Angular momenta are conserved: A₊ q̇⁺ = A₋ q̇⁻.
    assert!((i.a_plus * i.dq_plus - i.a_minus * dq).abs().max() < 1e-12);
}

#[test]
fn energy_is_conserved_without_torque() {
    let rhs = |x: &SMatrix<f64, 6, 1>| {
        let (q, dq) = (
            x.fixed_rows::<3>(0).into_owned(),
            x.fixed_rows::<3>(3).into_owned(),
        );
        let a = forward_dynamics::<ThreeLink>(&q, &dq, &Vector2::zeros());
        SMatrix::<f64, 6, 1>::from_iterator(dq.iter().chain(a.iter()).copied())
    };
    let energy = |x: &SMatrix<f64, 6, 1>| {
        let (q, dq) = (
            x.fixed_rows::<3>(0).into_owned(),
            x.fixed_rows::<3>(3).into_owned(),
        );
        kinetic_energy::<ThreeLink>(&q, &dq) + potential_energy::<ThreeLink>(&q)
    };
    let mut x = SMatrix::<f64, 6, 1>::from_column_slice(&[0.3, -0.4, 0.2, 1.0, -0.5, 2.0]);
    let e0 = energy(&x);
    let h = 1e-4;
    for _ in 0..20_000 {
        let k1 = rhs(&x);
        let k2 = rhs(&(x + 0.5 * h * k1));
        let k3 = rhs(&(x + 0.5 * h * k2));
        let k4 = rhs(&(x + h * k3));
        x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    let drift = (energy(&x) - e0).abs() / e0.abs();
    assert!(drift < 1e-9, "relative energy drift {drift:e} over 2 s");
    // The test is not vacuous: the motion exchanges a lot of energy between T and V.
    assert!(x.fixed_rows::<3>(0).iter().any(|v| v.abs() > 0.5));
}

#[test]
fn a_heavier_torso_changes_the_mass_matrix() {
    let tr = Trig::new(&Vector3::new(0.1, -0.2, 0.3));
    let (a, b) = (ThreeLink::mass_matrix(&tr), HeavyTorso::mass_matrix(&tr));
    assert!((a - b).abs().max() > 0.1, "{a} vs {b}");
    assert_ne!(ThreeLink::PARAMS, HeavyTorso::PARAMS);
    assert_eq!(ThreeLink::SOURCE, "model/three_link.toml");
}

#[test]
fn non_finite_states_give_non_finite_results() {
    let q = Vector3::new(f64::NAN, 0.0, 0.0);
    let a = forward_dynamics::<ThreeLink>(&q, &Vector3::zeros(), &Vector2::zeros());
    assert!(a.iter().any(|x| !x.is_finite()));
    assert!(impact::<ThreeLink>(&q, &Vector3::zeros()).is_none());
    assert!(Ldlt3::new(&Matrix3::from_element(f64::NAN)).is_none());
}

#[test]
fn with_model_dispatches_by_name() {
    let m = biped_dynamics::with_model!("heavy_torso", M => M::PARAMS.masses[2]);
    assert_eq!(m, Some(25.0));
    assert_eq!(biped_dynamics::with_model!("nope", M => M::NAME), None);
    assert_eq!(biped_dynamics::MODELS, &["heavy_torso", "three_link"]);
}
