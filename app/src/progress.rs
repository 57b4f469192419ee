//! What a run tells its front end while it works (a progress bar's position).

use biped_sim::control::{Controller, State};
use nalgebra::Vector2;

/// The controller with a callback at every impact (a front end's progress).
pub(crate) struct OnImpact<'a, C> {
    /// The controller.
    pub inner: C,
    /// Called with the step that starts after every impact.
    pub on_step: &'a mut dyn FnMut(usize),
}

impl<C: Controller> Controller for OnImpact<'_, C> {
    fn reset(&mut self, step: usize, x0: &State) {
        self.inner.reset(step, x0)
    }
    #[inline(always)]
    fn control(&mut self, t: f64, x: &State, step: usize) -> Vector2<f64> {
        self.inner.control(t, x, step)
    }
    fn on_impact(&mut self, step: usize, x_plus: &State) {
        (self.on_step)(step);
        self.inner.on_impact(step, x_plus)
    }
    fn period(&self, step: usize) -> Option<f64> {
        self.inner.period(step)
    }
}
