//! Keywords into the application layer's requests: the pieces every walking function shares
//! (the plant, the perturbations, vectors and whole numbers), each keyword read as the field it
//! is, its values left to the request to check.

use crate::error::app_error;
use biped_app::plant::{IntegratorKind, PlantRequest};
use biped_app::{Field, Perturbations, RequestError};
use pyo3::prelude::*;

/// `obj` as `N` numbers of the keyword of `field` (their values are the request's to check).
pub fn vector<const N: usize>(
    obj: Option<&Bound<'_, PyAny>>,
    field: Field,
) -> PyResult<Option<[f64; N]>> {
    obj.map(|o| crate::arrays::vector::<N>(o, field.keyword()))
        .transpose()
}

/// A whole number >= `min` of the keyword of `field` (a bool is not one); the request checks
/// any tighter range.
pub fn whole(obj: &Bound<'_, PyAny>, field: Field, min: u64) -> PyResult<u64> {
    let bad = || {
        app_error(RequestError::new(
            field,
            format!("must be a whole number >= {min}, got {obj}"),
        ))
    };
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(bad());
    }
    match obj.extract::<u64>() {
        Ok(v) if v >= min => Ok(v),
        _ => Err(bad()),
    }
}

/// A choice of the keyword of `field` as the request's type parses it.
pub fn choice<T>(name: &str, parse: impl Fn(&str) -> Result<T, RequestError>) -> PyResult<T> {
    parse(name).map_err(app_error)
}

/// The plant's integrator of `integrator`, `dt`, `rtol`, `atol`.
pub fn plant(
    integrator: Option<&str>,
    dt: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
) -> PyResult<PlantRequest> {
    Ok(PlantRequest {
        integrator: integrator
            .map(|n| choice(n, IntegratorKind::parse))
            .transpose()?,
        dt,
        rtol,
        atol,
    })
}

/// The perturbations' keywords of a walking function.
pub struct PerturbationKeywords<'a, 'py> {
    /// `hip_force`, N.
    pub hip_force: f64,
    /// `hip_force_ramp`, s.
    pub hip_force_ramp: f64,
    /// `noise_q`, rad.
    pub noise_q: Option<&'a Bound<'py, PyAny>>,
    /// `noise_dq`, rad/s.
    pub noise_dq: Option<&'a Bound<'py, PyAny>>,
    /// `noise_seed`.
    pub noise_seed: Option<&'a Bound<'py, PyAny>>,
    /// `push`, N·s.
    pub push: Option<f64>,
    /// `push_at`: step and seconds into it.
    pub push_at: Option<&'a Bound<'py, PyAny>>,
    /// `terrain`, m.
    pub terrain: Option<f64>,
    /// `terrain_seed`.
    pub terrain_seed: Option<&'a Bound<'py, PyAny>>,
}

impl PerturbationKeywords<'_, '_> {
    /// The request's perturbations; a terrain seed needs a terrain (as `--terrain-seed`
    /// needs `--terrain`).
    pub fn request(&self) -> PyResult<Perturbations> {
        if self.terrain_seed.is_some() && self.terrain.is_none() {
            return Err(app_error(RequestError::new(
                Field::TerrainSeed,
                "needs {terrain}: there is no terrain to seed",
            )));
        }
        let seed = |obj: Option<&Bound<'_, PyAny>>, field| {
            obj.map(|s| whole(s, field, 0))
                .transpose()
                .map(|s| s.unwrap_or(0))
        };
        Ok(Perturbations {
            hip_force: self.hip_force,
            hip_force_ramp: self.hip_force_ramp,
            noise_q: vector::<3>(self.noise_q, Field::NoiseQ)?,
            noise_dq: vector::<3>(self.noise_dq, Field::NoiseDq)?,
            noise_seed: seed(self.noise_seed, Field::NoiseSeed)?,
            push: self.push,
            push_at: vector::<2>(self.push_at, Field::PushAt)?,
            terrain: self.terrain,
            terrain_seed: seed(self.terrain_seed, Field::TerrainSeed)?,
        })
    }
}

/// The error of `row` and `params` given together.
pub fn row_and_params() -> PyErr {
    app_error(RequestError::pair(
        Field::Row,
        Field::Params,
        "give one of them: a row or a parameters file",
    ))
}
