//! Termination conditions. A budget is a deadline, an iteration count, or both; the overall
//! time limit is always a deadline, so it holds whatever the inner budgets say.

use std::time::{Duration, Instant};

#[derive(Clone, Copy, Debug)]
pub struct Budget {
    pub deadline: Option<Instant>,
    pub max_iters: Option<u64>,
}

impl Budget {
    pub fn seconds(s: f64) -> Budget {
        Budget {
            deadline: Some(Instant::now() + Duration::from_secs_f64(s.max(0.0))),
            max_iters: None,
        }
    }

    pub fn iterations(n: u64) -> Budget {
        Budget {
            deadline: None,
            max_iters: Some(n),
        }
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
        }
    }

    /// Has the budget run out after `iters` iterations?
    pub fn done(&self, iters: u64) -> bool {
        self.max_iters.is_some_and(|m| iters >= m)
            || self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    pub fn expired(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }
}
