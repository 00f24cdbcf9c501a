//! The excitation of [`crate::Controller::set_excitation`] (the runner's `dither`), shared
//! by the SISO and MIMO GPC: the values d per command, and the written commands law + d
//! within the law's saturation `u_limits`. The law's own state never sees d; the estimator
//! and the plant get [`Excitation::written`]. Allocates only in [`Excitation::new`].

use super::siso::clamp_command;

/// One law's excitation: d per command, whether any of it is non-zero, and the commands
/// law + d of the last [`Excitation::apply`].
#[derive(Debug, Clone)]
pub(super) struct Excitation {
    d: Vec<f64>,
    on: bool,
    written: Vec<f64>,
}

impl Excitation {
    /// No excitation for a law with `m` commands.
    pub(super) fn new(m: usize) -> Self {
        Self {
            d: vec![0.0; m],
            on: false,
            written: vec![0.0; m],
        }
    }

    /// Sets d (extra values ignored, missing ones kept); all zeros switch it off, so the
    /// law then runs exactly as without it.
    pub(super) fn set(&mut self, d: &[f64]) {
        for (e, &v) in self.d.iter_mut().zip(d) {
            *e = v;
        }
        self.on = self.d.iter().any(|&v| v != 0.0);
    }

    /// Forms the written commands law + d, clamped to `sat`, when the excitation is on
    /// (nothing otherwise).
    pub(super) fn apply(&mut self, law: &[f64], sat: Option<[f64; 2]>) {
        if self.on {
            for ((out, &l), &d) in self.written.iter_mut().zip(law).zip(&self.d) {
                let v = l + d;
                *out = clamp_command(v, v, sat, None);
            }
        }
    }

    /// The commands to write (and to regress on) after [`Excitation::apply`] with `law`:
    /// law + d when the excitation is on, `law` itself otherwise.
    pub(super) fn written<'a>(&'a self, law: &'a [f64]) -> &'a [f64] {
        if self.on {
            &self.written[..law.len()]
        } else {
            law
        }
    }
}
