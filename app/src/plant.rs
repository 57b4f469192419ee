//! The plant's integrator: `integrator`, `dt`, `rtol`, `atol` over a default (a parameters
//! file's integrator, or a command's own plant).

use crate::error::{AppError, RequestError};
use crate::field::Field;
use biped_sim::limits::{MAX_DT, MIN_DT};
use biped_sim::walk::{DEFAULT_ATOL, DEFAULT_DT, DEFAULT_RTOL};
use biped_sim::Integrator;

/// The integration methods by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntegratorKind {
    /// The adaptive Dormand–Prince 5(4) pair.
    Dopri,
    /// Classic fourth-order Runge–Kutta, fixed step.
    Rk4,
    /// Semi-implicit (symplectic) Euler, fixed step.
    SemiImplicit,
    /// Explicit Euler, fixed step.
    Euler,
}

impl IntegratorKind {
    /// Every method, in the order of [`Integrator::NAMES`].
    pub const ALL: [IntegratorKind; 4] = [
        IntegratorKind::Dopri,
        IntegratorKind::Rk4,
        IntegratorKind::SemiImplicit,
        IntegratorKind::Euler,
    ];

    /// The name (`dopri`, `rk4`, `semi-implicit`, `euler`).
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::Dopri => "dopri",
            IntegratorKind::Rk4 => "rk4",
            IntegratorKind::SemiImplicit => "semi-implicit",
            IntegratorKind::Euler => "euler",
        }
    }

    /// The method of `name`, else an error naming the field and the names.
    pub fn parse(name: &str) -> Result<Self, RequestError> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| {
                RequestError::new(
                    Field::Integrator,
                    format!(
                        "unknown integrator `{name}`; the integrators are {}",
                        Integrator::NAMES.join(", ")
                    ),
                )
            })
    }
}

/// The plant's integrator as a request gives it; [`PlantRequest::resolve`] puts it over a
/// default.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlantRequest {
    /// The method [default: the default's].
    pub integrator: Option<IntegratorKind>,
    /// The fixed-step methods' step, s.
    pub dt: Option<f64>,
    /// dopri's relative tolerance.
    pub rtol: Option<f64>,
    /// dopri's absolute tolerance.
    pub atol: Option<f64>,
}

fn positive(field: Field, v: f64) -> Result<f64, RequestError> {
    if !(v.is_finite() && v > 0.0) {
        return Err(RequestError::new(
            field,
            format!("must be a finite number > 0, got {v}"),
        ));
    }
    Ok(v)
}

impl PlantRequest {
    /// Whether the request names a method.
    pub fn chosen(&self) -> bool {
        self.integrator.is_some()
    }

    /// The integrator over `default` (a file's, or a command's plant; dopri without one):
    /// the request's method, else the default's; its settings, else the default's when it
    /// is the same method, else the library's defaults.
    pub fn resolve(&self, default: Option<Integrator>) -> Result<Integrator, AppError> {
        let name = match (self.integrator, default) {
            (Some(k), _) => k.name(),
            (None, Some(i)) => i.name(),
            (None, None) => IntegratorKind::Dopri.name(),
        };
        let fixed = name != "dopri";
        if let Some(dt) = self.dt {
            positive(Field::Dt, dt)?;
            if dt < MIN_DT {
                return Err(AppError::from(RequestError::new(
                    Field::Dt,
                    format!(
                        "must be at least {MIN_DT:e} s, got {dt:e} (a swing phase of up to 2 s \
                         would take more than 200000 steps)"
                    ),
                )));
            }
            if dt > MAX_DT {
                return Err(RequestError::new(
                    Field::Dt,
                    format!("must be at most {MAX_DT} s, got {dt}"),
                )
                .into());
            }
            if !fixed {
                return Err(RequestError::new(
                    Field::Dt,
                    "applies to the fixed-step integrators ({integrator} rk4, semi-implicit or \
                     euler), not dopri",
                )
                .into());
            }
        }
        for (field, v) in [(Field::Rtol, self.rtol), (Field::Atol, self.atol)] {
            if let Some(v) = v {
                if fixed {
                    return Err(RequestError::new(
                        field,
                        format!("applies to {{integrator}} dopri only, not {name}"),
                    )
                    .into());
                }
                if field == Field::Atol {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(RequestError::new(
                            field,
                            format!("must be a finite number >= 0, got {v}"),
                        )
                        .into());
                    }
                } else {
                    positive(field, v)?;
                }
            }
        }
        // Defaults from `default` when it is the same method.
        let (mut dt, mut rtol, mut atol) = (DEFAULT_DT, DEFAULT_RTOL, DEFAULT_ATOL);
        if let Some(i) = default.filter(|i| i.name() == name) {
            match i {
                Integrator::Dopri { rtol: r, atol: t } => (rtol, atol) = (r, t),
                _ => dt = i.dt().unwrap_or(dt),
            }
        }
        let i = Integrator::from_name(
            name,
            self.dt.unwrap_or(dt),
            self.rtol.unwrap_or(rtol),
            self.atol.unwrap_or(atol),
        )
        .unwrap_or_default();
        i.validate()?;
        Ok(i)
    }
}
