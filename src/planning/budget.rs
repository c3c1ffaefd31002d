//! Termination conditions. A budget is a deadline, an iteration count, or both; the overall
//! time limit is always a deadline, so it holds whatever the inner budgets say.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Lets another thread stop a running planner (the viewer's Reset). The flag is a leaked
/// `'static` atomic, one byte per token that is never freed: that keeps `Budget` `Copy`
/// (budgets are copied into every segment and tree), the check one atomic load, and tokens
/// independent of each other, at a cost of a byte per stepped run.
#[derive(Clone, Copy, Debug)]
pub struct CancelToken(&'static AtomicBool);

impl CancelToken {
    #[allow(clippy::new_without_default)]
    pub fn new() -> CancelToken {
        CancelToken(Box::leak(Box::new(AtomicBool::new(false))))
    }

    pub fn cancel(self) {
        self.0.store(true, Ordering::Relaxed);
    }

    pub fn is_cancelled(self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

#[derive(Clone, Copy, Debug)]
pub struct Budget {
    pub deadline: Option<Instant>,
    pub max_iters: Option<u64>,
    /// Ends the budget early when cancelled, whatever the deadline says.
    pub cancel: Option<CancelToken>,
}

impl Budget {
    pub fn seconds(s: f64) -> Budget {
        Budget {
            deadline: Some(Instant::now() + Duration::from_secs_f64(s.max(0.0))),
            max_iters: None,
            cancel: None,
        }
    }

    pub fn iterations(n: u64) -> Budget {
        Budget {
            deadline: None,
            max_iters: Some(n),
            cancel: None,
        }
    }

    /// No limit at all (the topology shown in the app and printed by `tapom topology`).
    pub fn unlimited() -> Budget {
        Budget {
            deadline: None,
            max_iters: None,
            cancel: None,
        }
    }

    pub fn with_cancel(self, cancel: Option<CancelToken>) -> Budget {
        Budget { cancel, ..self }
    }

    /// The tighter of two budgets (e.g. a segment budget inside the overall limit).
    pub fn within(self, outer: &Budget) -> Budget {
        let deadline = match (self.deadline, outer.deadline) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        let max_iters = match (self.max_iters, outer.max_iters) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        Budget {
            deadline,
            max_iters,
            cancel: self.cancel.or(outer.cancel),
        }
    }

    /// Has the budget run out after `iters` iterations?
    pub fn done(&self, iters: u64) -> bool {
        self.max_iters.is_some_and(|m| iters >= m) || self.expired()
    }

    pub fn expired(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
            || self.cancel.is_some_and(|c| c.is_cancelled())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cancelled_token_ends_only_its_own_budgets() {
        let (a, b) = (CancelToken::new(), CancelToken::new());
        let outer = Budget::seconds(100.0).with_cancel(Some(a));
        let inner = Budget::iterations(10).within(&outer);
        let other = Budget::seconds(100.0).with_cancel(Some(b));
        assert!(!inner.done(0) && !other.done(0));
        a.cancel();
        assert!(inner.done(0) && outer.expired());
        assert!(!other.done(0), "b is not cancelled by a");
    }

    /// Deadlines without a clock race: one in the past has expired, one a day ahead has
    /// not; `within` keeps the earlier deadline and the smaller iteration count of the two,
    /// whichever side holds them, and an unlimited budget never ends.
    #[test]
    fn deadlines_and_iterations_combine_to_the_tighter() {
        let past = Budget {
            deadline: Some(Instant::now() - Duration::from_millis(1)),
            max_iters: None,
            cancel: None,
        };
        let day = Budget::seconds(86_400.0);
        assert!(past.expired() && past.done(0));
        assert!(!day.expired() && !day.done(u64::MAX));
        assert!(
            Budget::seconds(0.0).expired(),
            "a zero budget is over at once"
        );
        assert!(Budget::seconds(-5.0).expired(), "a negative one too");
        for b in [
            Budget::iterations(7).within(&past),
            past.within(&Budget::iterations(7)),
        ] {
            assert_eq!(b.deadline, past.deadline);
            assert_eq!(b.max_iters, Some(7));
            assert!(b.expired());
        }
        let both = Budget::iterations(7)
            .within(&day)
            .within(&Budget::iterations(3));
        assert_eq!(both.max_iters, Some(3));
        assert_eq!(both.deadline, day.deadline);
        assert!(!both.done(2) && both.done(3));
        let nested = day.within(&Budget::seconds(1.0));
        assert!(nested.deadline < day.deadline);
        let never = Budget::unlimited();
        assert!(!never.expired() && !never.done(u64::MAX));
        assert_eq!(never.within(&day).deadline, day.deadline);
    }
}
