//! Unilateral mass-damper-spring contact environments along x and/or y, (2-18) and (2-44).
//!
//! An axis has a wall at `wall_m` and a side `+1` (the environment occupies
//! `pos > wall_m`) or `-1` (`pos < wall_m`). The penetration is
//! `delta = side (pos - wall_m)`. While `delta > 0` the environment pushes back with
//! `f = max(0, k delta + d delta')` plus, when `m > 0`, the inertia `m delta''` of the
//! environment mass riding with the tip; it never pulls. The force the tip exerts on the
//! environment along the axis, `side * f`, is the measured `fx`/`fy`; its reaction acts on
//! the arm through `J^T` (2-35).

/// One contact axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactAxis {
    /// Whether this axis has an environment.
    pub enabled: bool,
    /// Wall position, metres (x or y in the arm's base frame).
    pub wall_m: f64,
    /// `+1.0`: environment at `pos > wall_m`; `-1.0`: at `pos < wall_m`.
    pub side: f64,
    /// Stiffness `k_e`, N/m.
    pub k_n_per_m: f64,
    /// Damping `d_e`, N s/m.
    pub d_n_s_per_m: f64,
    /// Mass `m_e`, kg.
    pub m_kg: f64,
}

impl Default for ContactAxis {
    fn default() -> Self {
        ContactAxis {
            enabled: false,
            wall_m: 0.0,
            side: 1.0,
            k_n_per_m: 5000.0,
            d_n_s_per_m: 80.0,
            m_kg: 0.0,
        }
    }
}

impl ContactAxis {
    /// Penetration `delta` (m) at position `pos_m`.
    #[inline]
    pub fn penetration(&self, pos_m: f64) -> f64 {
        self.side * (pos_m - self.wall_m)
    }

    /// Whether the tip is in contact at `pos_m`.
    #[inline]
    pub fn in_contact(&self, pos_m: f64) -> bool {
        self.enabled && self.penetration(pos_m) > 0.0
    }

    /// Spring-damper part of the force the tip exerts along the axis (signed by `side`),
    /// N, without the environment-mass term; zero out of contact.
    #[inline]
    pub fn spring_damper_force(&self, pos_m: f64, vel_m_s: f64) -> f64 {
        if !self.in_contact(pos_m) {
            return 0.0;
        }
        let delta = self.penetration(pos_m);
        let ddelta = self.side * vel_m_s;
        self.side * (self.k_n_per_m * delta + self.d_n_s_per_m * ddelta).max(0.0)
    }

    /// Mass in contact (kg): `m_e` while in contact, else 0.
    #[inline]
    pub fn mass_in_contact(&self, pos_m: f64) -> f64 {
        if self.in_contact(pos_m) {
            self.m_kg
        } else {
            0.0
        }
    }
}
