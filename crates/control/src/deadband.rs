//! Inverse dead-band: a command pre-compensator for a valve that does not respond to
//! commands inside ±`band` (the chapter-6 rig's ±0.4 V). Beyond the thesis, which lets
//! GPC's integral action carry the command across the dead-band instead.
//!
//! A valve with a continuous dead-band maps a command v to `sign(v)·(|v| − band)` outside
//! it and to 0 inside. Feeding it `v = u + sign(u)·band` makes the pair the identity
//! `u ↦ u`, so the law and its estimator see a valve without a dead-band. The jump of
//! `2·band` at u = 0 would make the command chatter between the dead-band's edges while
//! the law hovers about zero, so inside `|u| < smooth` the compensator is the straight
//! line through the origin and the point `(smooth, smooth + band)`: continuous and odd,
//! and exact (identity through the valve) for `|u| ≥ smooth`.
//!
//! Units: `u`, `band` and `smooth` are in the command's unit (volts on the rig). The law
//! should be limited to the valve's range minus `band`, or the compensated command is
//! saturated by the valve.

/// The compensator `u ↦ v` (see the module doc). Copy, allocation-free, branch and two
/// multiplies per sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeadBandInverse {
    band: f64,
    smooth: f64,
}

impl DeadBandInverse {
    /// A compensator for a dead-band of half-width `band` (≥ 0), linear inside
    /// `|u| < smooth` (> 0). Errors name the value and what would be right.
    pub fn new(band: f64, smooth: f64) -> Result<Self, String> {
        if !(band.is_finite() && band >= 0.0) {
            return Err(format!(
                "dead-band compensation: band {band} must be a finite number >= 0"
            ));
        }
        if !(smooth.is_finite() && smooth > 0.0) {
            return Err(format!(
                "dead-band compensation: smoothing width {smooth} must be a finite number > 0"
            ));
        }
        Ok(Self { band, smooth })
    }

    /// The half-width of the compensated dead-band.
    pub fn band(&self) -> f64 {
        self.band
    }

    /// The command to send for the law's command `u`.
    #[inline]
    pub fn apply(&self, u: f64) -> f64 {
        if u.abs() >= self.smooth {
            u + self.band.copysign(u)
        } else {
            // u·(band + smooth)/smooth, written so that band = 0 is exactly u.
            u + u * (self.band / self.smooth)
        }
    }

    /// The law's command whose compensation is the voltage `v`: the inverse of
    /// [`DeadBandInverse::apply`] (both are odd and strictly increasing). The runner uses
    /// it to tell a law which command a clamped voltage stands for
    /// (`Controller::set_applied`).
    #[inline]
    pub fn invert(&self, v: f64) -> f64 {
        if v.abs() >= self.smooth + self.band {
            v - self.band.copysign(v)
        } else {
            v / (1.0 + self.band / self.smooth)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The valve's continuous dead-band, written independently of the compensator.
    fn valve(v: f64, band: f64) -> f64 {
        if v > band {
            v - band
        } else if v < -band {
            v + band
        } else {
            0.0
        }
    }

    #[test]
    fn through_the_valve_it_is_the_identity_outside_the_smoothing_band() {
        let c = DeadBandInverse::new(0.4, 0.05).unwrap();
        for i in -2000..=2000 {
            let u = i as f64 * 1e-3;
            let out = valve(c.apply(u), 0.4);
            if u.abs() >= 0.05 {
                assert!((out - u).abs() <= 1e-15, "u {u}: {out}");
            } else {
                // Inside, the valve passes (|u|·(band+smooth)/smooth − band)⁺: less than |u|.
                assert!(out.abs() <= u.abs() + 1e-15, "u {u}: {out}");
            }
        }
    }

    #[test]
    fn continuous_odd_and_monotone() {
        let c = DeadBandInverse::new(0.4, 0.05).unwrap();
        let s = 0.05;
        assert!((c.apply(s) - c.apply(s - 1e-12)).abs() < 1e-9);
        assert!((c.apply(-s) - c.apply(-s + 1e-12)).abs() < 1e-9);
        assert_eq!(c.apply(0.0), 0.0);
        let mut last = f64::NEG_INFINITY;
        for i in -3000..=3000 {
            let u = i as f64 * 1e-3;
            assert_eq!(c.apply(-u), -c.apply(u));
            assert!(c.apply(u) > last);
            last = c.apply(u);
        }
    }

    #[test]
    fn invert_undoes_apply() {
        let c = DeadBandInverse::new(0.4, 0.05).unwrap();
        for i in -3000..=3000 {
            let u = i as f64 * 1e-3;
            let back = c.invert(c.apply(u));
            assert!((back - u).abs() <= 1e-15, "u {u}: {back}");
        }
        // A voltage clamped at the valve's 10 V stands for the law's 9.6 V.
        assert!((c.invert(10.0) - 9.6).abs() <= 1e-15);
        assert!((c.invert(-10.0) + 9.6).abs() <= 1e-15);
    }

    #[test]
    fn zero_band_is_the_identity_and_bad_values_are_refused() {
        let c = DeadBandInverse::new(0.0, 0.1).unwrap();
        for u in [-1.0, -0.05, 0.0, 0.07, 2.0] {
            assert_eq!(c.apply(u), u);
        }
        assert!(DeadBandInverse::new(-0.1, 0.1)
            .unwrap_err()
            .contains("-0.1"));
        assert!(DeadBandInverse::new(0.4, 0.0).unwrap_err().contains("> 0"));
        assert!(DeadBandInverse::new(f64::NAN, 0.1).is_err());
    }
}
