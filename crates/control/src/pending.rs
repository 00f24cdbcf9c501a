//! The end-of-sample push of y(t), u(t) into a law's estimator regressors, held back until
//! the runner says which commands the plant actually got ([`crate::Controller::set_applied`]).
//!
//! A law computes u(t) in its step, but the runner may change it afterwards (the plant's
//! saturation, after a dead-band compensator). The estimator's next update regresses y(t+1)
//! on φ(t), which holds u(t); so the push of (y(t), u(t)) waits here: `set_applied`
//! replaces the commands and pushes, and a law whose runner never calls it pushes its own
//! commands at the start of its next step (or at the next `start`). Either way the
//! estimator's arithmetic is the same sequence of operations as an immediate push, so a
//! run whose applied commands equal the law's is bit-identical to one without the
//! feedback. Allocates only in [`PendingPush::new`].

/// The held-back (y, u) of one law: `p` outputs and `m` commands.
#[derive(Debug, Clone)]
pub(crate) struct PendingPush {
    y: Vec<f64>,
    u: Vec<f64>,
    pending: bool,
}

impl PendingPush {
    /// Nothing pending, for a law with `p` outputs and `m` commands.
    pub(crate) fn new(p: usize, m: usize) -> Self {
        Self {
            y: vec![0.0; p],
            u: vec![0.0; m],
            pending: false,
        }
    }

    /// Holds back y(t) and the law's u(t) (missing values keep the previous ones).
    pub(crate) fn hold(&mut self, y: &[f64], u: &[f64]) {
        for (d, &s) in self.y.iter_mut().zip(y) {
            *d = s;
        }
        for (d, &s) in self.u.iter_mut().zip(u) {
            *d = s;
        }
        self.pending = true;
    }

    /// Replaces the held-back commands by the applied ones (extra values ignored, missing
    /// ones kept), if a push is pending; a non-finite value keeps the law's command (the
    /// estimator would reject the whole update otherwise).
    pub(crate) fn replace_commands(&mut self, applied: &[f64]) {
        if self.pending {
            for (d, &s) in self.u.iter_mut().zip(applied) {
                if s.is_finite() {
                    *d = s;
                }
            }
        }
    }

    /// Drops a pending push (a new run starts).
    pub(crate) fn clear(&mut self) {
        self.pending = false;
    }

    /// The pending (y, u), once: `None` when nothing is pending.
    pub(crate) fn take(&mut self) -> Option<(&[f64], &[f64])> {
        if self.pending {
            self.pending = false;
            Some((&self.y, &self.u))
        } else {
            None
        }
    }
}
