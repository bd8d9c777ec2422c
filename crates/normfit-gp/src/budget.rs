//! When a fit stops: the caller's stop flag (Ctrl-C) and the time budget (`max_time`), checked
//! by every phase (each child of a generation, each polish round, each front entry), so that the
//! whole fit ends within the budget: the search until its share runs out, then the final steps
//! (the Pareto front, the polish) until the whole budget does.

use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The most of `max_time` the polish keeps for itself when a fit has one: the search stops at
/// `max_time` less the polish's estimated time ([`super::polish::Polish::estimate`]), at most
/// this share of it.
pub const POLISH_SHARE: f64 = 0.15;

/// A stop condition: a flag and a deadline, either optional.
#[derive(Debug, Clone, Copy, Default)]
pub struct Stop<'a> {
    flag: Option<&'a AtomicBool>,
    deadline: Option<Instant>,
}

impl<'a> Stop<'a> {
    /// Stops when `flag` is set or at `deadline`.
    pub fn new(flag: Option<&'a AtomicBool>, deadline: Option<Instant>) -> Stop<'a> {
        Stop { flag, deadline }
    }

    /// Never stops.
    pub fn never() -> Stop<'static> {
        Stop::default()
    }

    /// Whether to stop now.
    pub fn now(&self) -> bool {
        self.interrupted() || self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// Whether the flag is set.
    pub fn interrupted(&self) -> bool {
        self.flag.is_some_and(|f| f.load(Ordering::Relaxed))
    }
}

/// The deadlines of a fit started at `start` with `max_time` seconds, and the polish's
/// estimated seconds if it has one: (the search's, the whole fit's).
pub fn deadlines(
    start: Instant,
    spent_before: f64,
    max_time: Option<f64>,
    polish: Option<f64>,
) -> (Option<Instant>, Option<Instant>) {
    match max_time {
        None => (None, None),
        Some(t) => {
            let left = (t - spent_before).max(0.0);
            let search = match polish {
                Some(est) => left - est.clamp(0.0, POLISH_SHARE * t),
                None => left,
            };
            let at = |s: f64| start.checked_add(Duration::from_secs_f64(s.clamp(0.0, 1e9)));
            (at(search), at(left))
        }
    }
}

/// How a fit's time was spent (seconds); in a fit record's `time`, when it had a budget.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpent {
    /// The budget (`max_time`).
    pub budget: f64,
    /// The generations.
    pub search: f64,
    /// The Pareto front's constant optimization (with `pareto`).
    pub front: f64,
    /// The polish (with `polish`).
    pub polish: f64,
    /// The whole fit.
    pub total: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_polish_keeps_its_share_and_no_budget_never_stops() {
        let t = Instant::now();
        let (s, f) = deadlines(t, 0.0, Some(10.0), Some(100.0));
        let (s, f) = (s.unwrap() - t, f.unwrap() - t);
        assert!((s.as_secs_f64() - 8.5).abs() < 1e-9 && (f.as_secs_f64() - 10.0).abs() < 1e-9);
        let (s, _) = deadlines(t, 0.0, Some(10.0), Some(0.3));
        assert!((((s.unwrap() - t).as_secs_f64()) - 9.7).abs() < 1e-9);
        assert_eq!(deadlines(t, 0.0, None, Some(1.0)), (None, None));
        assert!(!Stop::never().now());
        let flag = AtomicBool::new(true);
        assert!(Stop::new(Some(&flag), None).now());
        assert!(Stop::new(None, Some(t)).now());
    }
}
