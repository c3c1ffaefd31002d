//! What planners may ask of the world, and nothing more (OMPL's `StateValidityChecker` and
//! `MotionValidator`): is a state valid, is a motion valid. Every planner is generic over
//! these two traits, so none of them knows the robot or the collision library, and their
//! unit tests run on [`AllValid`] and on a small 2-D world of discs ([`Discs`]).
//!
//! The motion check owns its end state: `motion_valid(a, b)` checks `b` (and assumes `a`
//! was checked), so an extension costs one call and no state is checked twice.

use crate::collision::{Checker, MotionCheck};

/// Is a state valid?
pub trait StateValidity {
    fn is_valid(&self, q: &[f64]) -> bool;
}

/// Is the straight motion `from -> to` valid? `from` is assumed valid; `to` is checked.
pub trait MotionValidity {
    fn motion_valid(&self, from: &[f64], to: &[f64]) -> bool;
}

/// Both: what a planner needs.
pub trait Validity: StateValidity + MotionValidity {}
impl<T: StateValidity + MotionValidity + ?Sized> Validity for T {}

impl<T: StateValidity + ?Sized> StateValidity for &T {
    fn is_valid(&self, q: &[f64]) -> bool {
        (**self).is_valid(q)
    }
}

impl<T: MotionValidity + ?Sized> MotionValidity for &T {
    fn motion_valid(&self, from: &[f64], to: &[f64]) -> bool {
        (**self).motion_valid(from, to)
    }
}

/// The scene's checker with the run's motion check: what real planning uses.
#[derive(Clone, Copy)]
pub struct CheckerSpace<'a> {
    pub checker: &'a Checker,
    pub motion: MotionCheck,
}

impl StateValidity for CheckerSpace<'_> {
    #[inline]
    fn is_valid(&self, q: &[f64]) -> bool {
        self.checker.is_valid(q)
    }
}

impl MotionValidity for CheckerSpace<'_> {
    #[inline]
    fn motion_valid(&self, from: &[f64], to: &[f64]) -> bool {
        self.checker.motion_valid(from, to, self.motion)
    }
}

/// Everything is valid: for testing a planner's own logic.
#[derive(Clone, Copy, Debug, Default)]
pub struct AllValid;

impl StateValidity for AllValid {
    fn is_valid(&self, _: &[f64]) -> bool {
        true
    }
}

impl MotionValidity for AllValid {
    fn motion_valid(&self, _: &[f64], _: &[f64]) -> bool {
        true
    }
}

/// A 2-D toy world: the plane with disc obstacles (centre, radius). A state is a point; a
/// motion is valid when the segment misses every disc (exact segment-disc distance).
#[derive(Clone, Debug, Default)]
pub struct Discs {
    pub discs: Vec<([f64; 2], f64)>,
}

impl Discs {
    fn clear_of(p: &[f64], c: &[f64; 2], r: f64) -> bool {
        (p[0] - c[0]).hypot(p[1] - c[1]) > r
    }
}

impl StateValidity for Discs {
    fn is_valid(&self, q: &[f64]) -> bool {
        q.len() == 2 && self.discs.iter().all(|(c, r)| Self::clear_of(q, c, *r))
    }
}

impl MotionValidity for Discs {
    fn motion_valid(&self, a: &[f64], b: &[f64]) -> bool {
        self.is_valid(b)
            && self.discs.iter().all(|(c, r)| {
                let d = [b[0] - a[0], b[1] - a[1]];
                let len2 = d[0] * d[0] + d[1] * d[1];
                let t = if len2 > 0.0 {
                    (((c[0] - a[0]) * d[0] + (c[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                Self::clear_of(&[a[0] + d[0] * t, a[1] + d[1] * t], c, *r)
            })
    }
}

/// Counts the calls made through it, so tests can see what a planner asked.
#[derive(Debug, Default)]
pub struct Counting<V> {
    pub inner: V,
    pub states: std::cell::Cell<u64>,
    pub motions: std::cell::Cell<u64>,
}

impl<V: StateValidity> StateValidity for Counting<V> {
    fn is_valid(&self, q: &[f64]) -> bool {
        self.states.set(self.states.get() + 1);
        self.inner.is_valid(q)
    }
}

impl<V: MotionValidity> MotionValidity for Counting<V> {
    fn motion_valid(&self, a: &[f64], b: &[f64]) -> bool {
        self.motions.set(self.motions.get() + 1);
        self.inner.motion_valid(a, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_disc_world_checks_segments_exactly() {
        let w = Discs {
            discs: vec![([0.0, 0.0], 1.0)],
        };
        assert!(!w.is_valid(&[0.5, 0.0]));
        assert!(w.is_valid(&[1.01, 0.0]));
        // passes 0.99 from the centre: blocked; 1.01: free
        assert!(!w.motion_valid(&[-2.0, 0.99], &[2.0, 0.99]));
        assert!(w.motion_valid(&[-2.0, 1.01], &[2.0, 1.01]));
        // both ends free, the middle through the disc
        assert!(!w.motion_valid(&[-2.0, 0.0], &[2.0, 0.0]));
    }
}
