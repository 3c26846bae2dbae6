//! Contact law along the line of action: backlash dead zone, Hunt–Crossley
//! impact damping with a coefficient of restitution, ramped mesh damping.

use crate::error::GearError;

/// Dead zone of total width 2b (seed 001 §3.2; seed 000 eq. 4-5):
/// h(x) = x − b for x > b, 0 for |x| ≤ b, x + b for x < −b.
/// Returns h and dh/dx.
#[inline]
pub fn dead_zone(x: f64, half_backlash: f64) -> (f64, f64) {
    if x > half_backlash {
        (x - half_backlash, 1.0)
    } else if x < -half_backlash {
        (x + half_backlash, 1.0)
    } else {
        (0.0, 0.0)
    }
}

/// Which flank carries load.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ContactState {
    /// No force: inside the backlash, or separating (the damped force would
    /// pull and is clipped to zero).
    #[default]
    Lash,
    /// Drive flank: x > b, force F > 0 (pinion pushes the wheel forward).
    Drive,
    /// Coast flank: x < −b, force F < 0.
    Coast,
}

/// Parameters of the contact force law.
///
/// With penetration p = |h(x)|, its rate ṗ and stiffness k(θ1), the force
/// magnitude is
///
/// F = [k p (1 + χ ṗ / v_i) + c_m ṗ S(p / p_d)]⁺,
///
/// where v_i is the impact speed of the current contact episode (from
/// [`ContactMemory`]), χ is calibrated so that a linear contact rebounds
/// with exactly `restitution`, and S is the C¹ smoothstep r²(3 − 2r)
/// (1 for r ≥ 1) that lets the viscous mesh damping c_m grow from zero.
/// Both dissipative terms vanish at p = 0, so the force is continuous at
/// contact entry and never pulls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLaw {
    /// Coefficient of restitution e of an impact, in (0, 1].
    pub restitution: f64,
    /// Floor on v_i and the value used when no impact has been recorded
    /// (m/s). Below it impacts dissipate less than `restitution` says. In
    /// sustained contact the Hunt–Crossley term is a viscous damping
    /// c = χ F / v_i: at the 0.1 m/s default, F = 5 kN and e = 0.8 that is
    /// 1.9e4 N·s/m, a damping ratio of about 0.09 on the second set
    /// (k̄ = 328 N/µm) with m_eff = 32 kg.
    pub reference_impact_speed: f64,
    /// Viscous mesh damping c_m (N·s/m), active in sustained contact.
    pub mesh_damping: f64,
    /// Penetration p_d over which c_m ramps in (m).
    pub damping_ramp: f64,
}

impl Default for ContactLaw {
    fn default() -> Self {
        Self {
            restitution: 0.8,
            reference_impact_speed: 0.1,
            mesh_damping: 0.0,
            damping_ramp: 1e-6,
        }
    }
}

impl ContactLaw {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), GearError> {
        if !(self.restitution > 0.0 && self.restitution <= 1.0) {
            return Err(GearError::Restitution {
                restitution: self.restitution,
            });
        }
        crate::error::require(
            self.reference_impact_speed > 0.0,
            "reference_impact_speed",
            self.reference_impact_speed,
            "must be positive",
        )?;
        crate::error::require(
            self.mesh_damping >= 0.0,
            "mesh_damping",
            self.mesh_damping,
            "must not be negative",
        )?;
        crate::error::require(
            self.damping_ramp > 0.0,
            "damping_ramp",
            self.damping_ramp,
            "must be positive",
        )?;
        Ok(())
    }
}

/// Exit speed ratio of the dimensionless linear Hunt–Crossley impact
/// y″ + [y (1 + χ y′)]⁺ = 0, y(0) = 0, y′(0) = 1: the coefficient of
/// restitution that χ produces. Classical RK4 with step 2·10⁻⁴ (the contact
/// lasts about π); separation when y returns to 0 or the force reaches 0
/// with y′ < 0 (afterwards y′ stays constant, so that is the exit speed).
pub fn hunt_crossley_restitution(chi: f64) -> f64 {
    let h = 2e-4;
    let acc = |y: f64, v: f64| -(y * (1.0 + chi * v)).max(0.0);
    let (mut y, mut v) = (0.0_f64, 1.0_f64);
    // The contact ends within t < π + 1/χ-bounded drift; cap the loop.
    for _ in 0..2_000_000 {
        let (k1y, k1v) = (v, acc(y, v));
        let (k2y, k2v) = (v + 0.5 * h * k1v, acc(y + 0.5 * h * k1y, v + 0.5 * h * k1v));
        let (k3y, k3v) = (v + 0.5 * h * k2v, acc(y + 0.5 * h * k2y, v + 0.5 * h * k2v));
        let (k4y, k4v) = (v + h * k3v, acc(y + h * k3y, v + h * k3v));
        y += h / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y);
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if v < 0.0 && (y <= 0.0 || y * (1.0 + chi * v) <= 0.0) {
            break;
        }
    }
    -v
}

/// The Hunt–Crossley factor χ that makes a linear contact rebound with
/// restitution `e`: bisection on ln χ of [`hunt_crossley_restitution`],
/// which falls monotonically from 1 (χ = 0) towards 1/χ (χ → ∞).
/// (Hunt & Crossley's χ = 3(1 − e)/2 is a first-order result for Hertz
/// contact; for a linear spring at e = 0.8 it rebounds with 0.833.)
pub fn hunt_crossley_factor(e: f64) -> Result<f64, GearError> {
    if !(e > 0.0 && e <= 1.0) {
        return Err(GearError::Restitution { restitution: e });
    }
    if e >= 1.0 - 1e-12 {
        return Ok(0.0);
    }
    // e(χ) > 1/(1 + χ) · (something ≤ 1); bracket generously.
    let (mut lo, mut hi) = ((1e-8_f64).ln(), (4.0 / e).ln());
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if hunt_crossley_restitution(mid.exp()) > e {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((0.5 * (lo + hi)).exp())
}

/// What the integrator remembers about the current contact episode, and
/// the event record it keeps. Update it with [`ContactMemory::observe`]
/// after each accepted step (not at trial states of a Newton iteration).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactMemory {
    /// State at the last accepted step.
    pub state: ContactState,
    /// While in lash: the approach speed |ẋ| of the last accepted step (the
    /// speed the next impact will have, exact in free flight). In contact:
    /// frozen at its entry value, the impact speed v_i of the episode (m/s).
    /// 0 means unknown; the law then uses its reference speed.
    pub impact_speed: f64,
    /// Largest |F| of the current (or last) contact episode (N).
    pub peak_force: f64,
    /// Number of lash-to-flank transitions seen.
    pub impacts: u64,
}

impl ContactMemory {
    /// Records an accepted step (see the field docs).
    pub fn observe(&mut self, out: &crate::mesh::MeshOutput) {
        if out.state == ContactState::Lash {
            self.impact_speed = out.x_rate.abs();
        } else {
            if self.state == ContactState::Lash {
                self.impacts += 1;
                self.peak_force = 0.0;
            }
            self.peak_force = self.peak_force.max(out.force.abs());
        }
        self.state = out.state;
    }
}
