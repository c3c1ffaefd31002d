//! Termination conditions. A budget is a deadline, an iteration count, or both; the overall
//! time limit is always a deadline, so it holds whatever the inner budgets say.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Lets another thread stop a running planner (the viewer's Reset and Plan-again). Tokens are
/// numbered in the order they are made; cancelling one cancels every older one too, which is
/// what the viewer wants (only its newest run matters) and keeps the token `Copy` and the
/// check one atomic load.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CancelToken(u64);

static NEXT_TOKEN: AtomicU64 = AtomicU64::new(1);
static CANCELLED_UP_TO: AtomicU64 = AtomicU64::new(0);

impl CancelToken {
    #[allow(clippy::new_without_default)]
    pub fn new() -> CancelToken {
        CancelToken(NEXT_TOKEN.fetch_add(1, Ordering::Relaxed))
    }

    pub fn cancel(self) {
        CANCELLED_UP_TO.fetch_max(self.0, Ordering::Relaxed);
    }

    pub fn is_cancelled(self) -> bool {
        CANCELLED_UP_TO.load(Ordering::Relaxed) >= self.0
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
