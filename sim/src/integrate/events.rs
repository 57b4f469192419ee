//! Event functions `g(t, x)` whose zero crossings stop or mark a run (report §2.5: the swing
//! foot reaching the ground).

use nalgebra::SVector;

use super::EventHit;

/// Which zero crossings of `g` count, as scipy's `event.direction`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Direction {
    /// `g` goes from positive to ≤ 0 (scipy direction −1), e.g. a foot moving down to the ground.
    Falling,
    /// `g` goes from negative to ≥ 0 (scipy direction +1).
    Rising,
    /// Either crossing (scipy direction 0).
    #[default]
    Either,
}

impl Direction {
    /// scipy's convention: negative → [`Falling`](Self::Falling), positive →
    /// [`Rising`](Self::Rising), zero → [`Either`](Self::Either).
    pub fn from_sign(sign: i32) -> Self {
        match sign {
            s if s < 0 => Direction::Falling,
            0 => Direction::Either,
            _ => Direction::Rising,
        }
    }

    /// Did `g` cross zero in this direction between two consecutive values?
    ///
    /// A value that *starts* at exactly 0 is not a crossing (so a run that starts on the event
    /// surface, like a foot that has just landed, does not fire at once); one that *ends* at 0
    /// is. A NaN value never crosses.
    #[inline(always)]
    pub fn crossed(self, g_old: f64, g_new: f64) -> bool {
        let down = g_old > 0.0 && g_new <= 0.0;
        let up = g_old < 0.0 && g_new >= 0.0;
        match self {
            Direction::Falling => down,
            Direction::Rising => up,
            Direction::Either => down || up,
        }
    }
}

/// A set of `M` event functions, evaluated together at once.
///
/// Implemented by [`Events`] and by [`NoEvents`] (`M = 0`).
pub trait EventSet<const N: usize, const M: usize> {
    /// Values of the `M` event functions at `(t, x)`.
    fn values(&mut self, t: f64, x: &SVector<f64, N>) -> [f64; M];
    /// Crossing direction of event `i`.
    fn direction(&self, i: usize) -> Direction;
    /// Whether event `i` ends the run.
    fn terminal(&self, i: usize) -> bool;
}

/// `M` event functions `g(t, x) -> [f64; M]`, each with its direction and terminal flag.
///
/// Only sign changes between the ends of a step are detected (as scipy does), so a function
/// that crosses zero twice within one step is missed; bound the step with
/// [`Dopri5::with_max_step`](super::Dopri5::with_max_step) if that matters.
#[derive(Debug, Clone, Copy)]
pub struct Events<G, const M: usize> {
    /// The event functions.
    pub g: G,
    /// Crossing direction of each function.
    pub direction: [Direction; M],
    /// Whether each function ends the run.
    pub terminal: [bool; M],
}

impl<G, const M: usize> Events<G, M> {
    /// `M` event functions with their directions and terminal flags.
    pub fn new(g: G, direction: [Direction; M], terminal: [bool; M]) -> Self {
        Events {
            g,
            direction,
            terminal,
        }
    }
}

/// A single event function `g(t, x) -> f64` (index 0).
pub fn event<const N: usize, G>(
    mut g: G,
    direction: Direction,
    terminal: bool,
) -> Events<impl FnMut(f64, &SVector<f64, N>) -> [f64; 1], 1>
where
    G: FnMut(f64, &SVector<f64, N>) -> f64,
{
    Events::new(
        move |t, x: &SVector<f64, N>| [g(t, x)],
        [direction],
        [terminal],
    )
}

impl<G, const N: usize, const M: usize> EventSet<N, M> for Events<G, M>
where
    G: FnMut(f64, &SVector<f64, N>) -> [f64; M],
{
    #[inline(always)]
    fn values(&mut self, t: f64, x: &SVector<f64, N>) -> [f64; M] {
        (self.g)(t, x)
    }
    #[inline(always)]
    fn direction(&self, i: usize) -> Direction {
        self.direction[i]
    }
    #[inline(always)]
    fn terminal(&self, i: usize) -> bool {
        self.terminal[i]
    }
}

/// No event functions.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoEvents;

impl<const N: usize> EventSet<N, 0> for NoEvents {
    #[inline(always)]
    fn values(&mut self, _t: f64, _x: &SVector<f64, N>) -> [f64; 0] {
        []
    }
    fn direction(&self, _i: usize) -> Direction {
        Direction::Either
    }
    fn terminal(&self, _i: usize) -> bool {
        false
    }
}

/// Bookkeeping shared by the drivers: given the event values at both ends of a step, locate
/// every crossing with `locate(events, i) -> (t, x)`, record them in time order and return the first
/// terminal one (which truncates the step).
#[inline]
pub(crate) fn process_crossings<const N: usize, const M: usize, E, L>(
    events: &mut E,
    g_old: &[f64; M],
    g_new: &[f64; M],
    mut locate: L,
    last_event: &mut Option<EventHit<N>>,
    n_events: &mut usize,
) -> Option<EventHit<N>>
where
    E: EventSet<N, M>,
    L: FnMut(&mut E, usize) -> (f64, SVector<f64, N>),
{
    let mut found: [Option<(f64, SVector<f64, N>)>; M] = [None; M];
    let mut any = false;
    for i in 0..M {
        if events.direction(i).crossed(g_old[i], g_new[i]) {
            found[i] = Some(locate(events, i));
            any = true;
        }
    }
    if !any {
        return None;
    }
    // Report in time order (M is small: selection by repeated minimum).
    loop {
        let mut best: Option<(usize, f64)> = None;
        for (i, hit) in found.iter().enumerate() {
            if let Some((t, _)) = hit {
                if best.is_none_or(|(_, tb)| *t < tb) {
                    best = Some((i, *t));
                }
            }
        }
        let (i, _) = best?;
        let (t, x) = found[i].take().expect("selected event is present");
        let hit = EventHit { index: i, t, x };
        *last_event = Some(hit);
        *n_events += 1;
        if events.terminal(i) {
            return Some(hit);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_rules() {
        assert!(Direction::Falling.crossed(1.0, -1.0));
        assert!(Direction::Falling.crossed(1.0, 0.0));
        assert!(!Direction::Falling.crossed(0.0, -1.0));
        assert!(!Direction::Falling.crossed(-1.0, 1.0));
        assert!(Direction::Rising.crossed(-1.0, 1.0));
        assert!(!Direction::Rising.crossed(1.0, -1.0));
        assert!(Direction::Either.crossed(1.0, -1.0) && Direction::Either.crossed(-1.0, 1.0));
        assert!(!Direction::Either.crossed(f64::NAN, 1.0));
        assert_eq!(Direction::from_sign(-1), Direction::Falling);
        assert_eq!(Direction::from_sign(0), Direction::Either);
        assert_eq!(Direction::from_sign(1), Direction::Rising);
    }

    #[test]
    fn crossings_in_time_order_until_terminal() {
        let mut ev = Events::new(
            |_t: f64, _x: &SVector<f64, 1>| [0.0; 3],
            [Direction::Either; 3],
            [false, true, false],
        );
        let mut last = None;
        let mut n = 0;
        // Event 0 at t = 0.3 (non-terminal), 1 at 0.5 (terminal), 2 at 0.7 (after: dropped).
        let times = [0.3, 0.5, 0.7];
        let hit = process_crossings(
            &mut ev,
            &[1.0, 1.0, 1.0],
            &[-1.0, -1.0, -1.0],
            |_, i| (times[i], SVector::<f64, 1>::new(i as f64)),
            &mut last,
            &mut n,
        );
        assert_eq!(hit.map(|h| (h.index, h.t)), Some((1, 0.5)));
        assert_eq!(n, 2);
        assert_eq!(last.map(|h| h.index), Some(1));
    }
}
