//! Simulation of the three-link planar biped (report §2.4–2.5).
//!
//! * [`integrate`]: fixed-step and adaptive integrators with event location, abort checks and
//!   fixed-rate observers (report §2.5);
//! * [`study`]: the report's §2.5 integrator study on the undamped harmonic oscillator.

pub mod integrate;
pub mod study;
