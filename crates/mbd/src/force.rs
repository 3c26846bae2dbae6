//! Force elements: one small trait, acting on markers.
//!
//! An element reads the states of its markers and returns a wrench on each
//! (force and torque about the marker origin, world axes). Its Newton
//! matrix contribution is `c_k (−∂W/∂x) + c_c (−∂W/∂ẋ)` in marker
//! coordinates `(δp, δφ, δv, δω)` (world, `R ← exp(δφ̂) R`); the default
//! computes it by central differences of [`ForceElement::wrenches`], an
//! element may give it in closed form. The system maps both through the
//! marker Jacobians into the residual and into the preallocated sparse slots
//! of the iteration matrix.

use crate::law::TimeLaw;
use crate::marker::{MarkerId, MarkerState};
use crate::rotation::{exp_so3, V3};

/// Most markers a force element may act on.
pub const MAX_FORCE_MARKERS: usize = 4;

/// Force and torque on a marker, world axes; torque about the marker origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench {
    /// Force \[N\].
    pub force: V3,
    /// Torque \[N m\].
    pub torque: V3,
}

impl Default for Wrench {
    fn default() -> Self {
        Self {
            force: V3::zeros(),
            torque: V3::zeros(),
        }
    }
}

/// A force element.
pub trait ForceElement: Send + Sync + core::fmt::Debug {
    /// Unique name.
    fn name(&self) -> &str;
    /// Markers it acts on (≤ [`MAX_FORCE_MARKERS`]).
    fn markers(&self) -> &[MarkerId];
    /// Wrench on each marker (ordered as [`ForceElement::markers`]).
    fn wrenches(&self, t: f64, states: &[MarkerState], out: &mut [Wrench]);
    /// `out[(6a + r) · 6m + 6b + c] = c_k (−∂W_a,r/∂x_b,c) + c_c (−∂W_a,r/∂ẋ_b,c)`,
    /// `m` markers, `W = (force, torque)`, `x = (δp, δφ)`, `ẋ = (v, ω)`.
    fn jacobian(&self, t: f64, states: &[MarkerState], c_k: f64, c_c: f64, out: &mut [f64]) {
        fd_wrench_jacobian(self, t, states, c_k, c_c, out);
    }
}

/// Central-difference Jacobian of an element's wrenches (the default of
/// [`ForceElement::jacobian`]); steps 1e-7 m, rad, m/s, rad/s scaled by
/// the state magnitude.
pub fn fd_wrench_jacobian<F: ForceElement + ?Sized>(
    el: &F,
    t: f64,
    states: &[MarkerState],
    c_k: f64,
    c_c: f64,
    out: &mut [f64],
) {
    let m = states.len();
    let n = 6 * m;
    out[..n * n].iter_mut().for_each(|x| *x = 0.0);
    let mut s = [states[0]; MAX_FORCE_MARKERS];
    s[..m].copy_from_slice(states);
    let mut wp = [Wrench::default(); MAX_FORCE_MARKERS];
    let mut wm = [Wrench::default(); MAX_FORCE_MARKERS];
    for b in 0..m {
        for c in 0..12 {
            let fac = if c < 6 { c_k } else { c_c };
            if fac == 0.0 {
                continue;
            }
            let base = states[b];
            let scale = match c {
                0..=2 => 1.0 + base.pose.p.norm(),
                3..=5 => 1.0,
                6..=8 => 1.0 + base.vel.norm(),
                _ => 1.0 + base.omega.norm(),
            };
            let h = 1e-7 * scale;
            for (sign, w) in [(1.0, &mut wp), (-1.0, &mut wm)] {
                let mut st = base;
                let mut e = V3::zeros();
                e[c % 3] = sign * h;
                match c / 3 {
                    0 => st.pose.p += e,
                    1 => st.pose.r = exp_so3(&e).to_rotation_matrix().into_inner() * st.pose.r,
                    2 => st.vel += e,
                    _ => st.omega += e,
                }
                s[b] = st;
                el.wrenches(t, &s[..m], &mut w[..m]);
            }
            s[b] = base;
            let col = 6 * b + c % 6;
            for a in 0..m {
                for r in 0..3 {
                    out[(6 * a + r) * n + col] -=
                        fac * (wp[a].force[r] - wm[a].force[r]) / (2.0 * h);
                    out[(6 * a + 3 + r) * n + col] -=
                        fac * (wp[a].torque[r] - wm[a].torque[r]) / (2.0 * h);
                }
            }
        }
    }
}

/// Twist angle of marker j about marker i's z axis, `atan2(x_j·y_i, x_j·x_i)`
/// (in (−π, π\]; for twists, not for accumulated rotation), and its rate.
fn twist(si: &MarkerState, sj: &MarkerState) -> (f64, f64, V3) {
    let (xi, yi, zi, xj) = (
        si.pose.axis(0),
        si.pose.axis(1),
        si.pose.axis(2),
        sj.pose.axis(0),
    );
    let th = xj.dot(&yi).atan2(xj.dot(&xi));
    (th, (sj.omega - si.omega).dot(&zi), zi)
}

/// A torque along axis `axis_local` of one marker, magnitude `law(t)` \[N m\].
#[derive(Debug)]
pub struct AppliedTorque {
    name: String,
    markers: [MarkerId; 1],
    axis_local: V3,
    law: Box<dyn TimeLaw>,
}

impl AppliedTorque {
    /// Torque `law(t) · axis_local` (marker axes, normalised) on `marker`.
    #[must_use]
    pub fn new(
        name: impl Into<String>,
        marker: MarkerId,
        axis_local: V3,
        law: Box<dyn TimeLaw>,
    ) -> Self {
        Self {
            name: name.into(),
            markers: [marker],
            axis_local: axis_local.normalize(),
            law,
        }
    }
}

impl ForceElement for AppliedTorque {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn wrenches(&self, t: f64, s: &[MarkerState], out: &mut [Wrench]) {
        out[0] = Wrench {
            force: V3::zeros(),
            torque: s[0].pose.r * self.axis_local * self.law.value(t),
        };
    }
}

/// A force along `direction_local` of one marker, at its origin, magnitude
/// `law(t)` \[N\].
#[derive(Debug)]
pub struct AppliedForce {
    name: String,
    markers: [MarkerId; 1],
    direction_local: V3,
    law: Box<dyn TimeLaw>,
}

impl AppliedForce {
    /// Force `law(t) · direction_local` (marker axes, normalised).
    #[must_use]
    pub fn new(
        name: impl Into<String>,
        marker: MarkerId,
        direction_local: V3,
        law: Box<dyn TimeLaw>,
    ) -> Self {
        Self {
            name: name.into(),
            markers: [marker],
            direction_local: direction_local.normalize(),
            law,
        }
    }
}

impl ForceElement for AppliedForce {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn wrenches(&self, t: f64, s: &[MarkerState], out: &mut [Wrench]) {
        out[0] = Wrench {
            force: s[0].pose.r * self.direction_local * self.law.value(t),
            torque: V3::zeros(),
        };
    }
}

/// Torsional spring–damper about marker i's z axis:
/// torque on j `−T(θ − θ0, θ̇) z_i`, opposite on i, with
/// `T(θ, θ̇) = k d + k3 d³ + c θ̇` on the elastic deflection `d`.
///
/// With a free play (`lash` b > 0, total) the spring takes the deflection
/// beyond it, `d = θ − b/2` for θ > b/2, `θ + b/2` for θ < −b/2, 0 inside,
/// and the damping acts only in contact (d ≠ 0): no torque at all inside
/// the gap. Without free play (b = 0) `d = θ` and the damping acts
/// everywhere. `k3 = cubic` hardens (> 0) the spring; with b = k3 = 0 it is
/// the linear `k (θ − θ0) + c θ̇`, evaluated as such.
#[derive(Debug, Clone, PartialEq)]
pub struct RotationalSpringDamper {
    name: String,
    markers: [MarkerId; 2],
    /// Stiffness \[N m/rad\].
    pub k: f64,
    /// Damping \[N m s/rad\].
    pub c: f64,
    /// Free twist angle \[rad\].
    pub theta0: f64,
    /// Total free play b \[rad\] (≥ 0), centred on `theta0`.
    pub lash: f64,
    /// Cubic stiffness k3 \[N m/rad³\].
    pub cubic: f64,
}

impl RotationalSpringDamper {
    /// Between markers i and j.
    #[must_use]
    pub fn new(name: impl Into<String>, i: MarkerId, j: MarkerId, k: f64, c: f64) -> Self {
        Self {
            name: name.into(),
            markers: [i, j],
            k,
            c,
            theta0: 0.0,
            lash: 0.0,
            cubic: 0.0,
        }
    }

    /// With a total free play `lash` \[rad\] and a cubic stiffness
    /// `cubic` \[N m/rad³\].
    #[must_use]
    pub fn with_lash_cubic(mut self, lash: f64, cubic: f64) -> Self {
        self.lash = lash;
        self.cubic = cubic;
        self
    }

    /// Elastic deflection d of a twist `th` (from `theta0`): `th` less the
    /// half free play beyond it, 0 inside the gap.
    pub fn deflection(&self, th: f64) -> f64 {
        let h = 0.5 * self.lash;
        if h <= 0.0 {
            th
        } else if th > h {
            th - h
        } else if th < -h {
            th + h
        } else {
            0.0
        }
    }

    /// Torque magnitude `k d + k3 d³ + c θ̇` at twist `th` (from `theta0`)
    /// and rate `thd`, and its derivatives with respect to both.
    pub fn torque_law(&self, th: f64, thd: f64) -> (f64, f64, f64) {
        if self.lash == 0.0 && self.cubic == 0.0 {
            return (self.k * th + self.c * thd, self.k, self.c);
        }
        let d = self.deflection(th);
        if self.lash > 0.0 && d == 0.0 {
            return (0.0, 0.0, 0.0);
        }
        (
            self.k * d + self.cubic * d * d * d + self.c * thd,
            self.k + 3.0 * self.cubic * d * d,
            self.c,
        )
    }
}

impl ForceElement for RotationalSpringDamper {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn wrenches(&self, _t: f64, s: &[MarkerState], out: &mut [Wrench]) {
        let (th, thd, z) = twist(&s[0], &s[1]);
        let tq = z * self.torque_law(th - self.theta0, thd).0;
        out[0] = Wrench {
            force: V3::zeros(),
            torque: tq,
        };
        out[1] = Wrench {
            force: V3::zeros(),
            torque: -tq,
        };
    }
}

/// Point-to-point spring–damper between the marker origins: tension
/// `k (L − l0) + c L̇` pulls them together.
#[derive(Debug, Clone, PartialEq)]
pub struct TranslationalSpringDamper {
    name: String,
    markers: [MarkerId; 2],
    /// Stiffness \[N/m\].
    pub k: f64,
    /// Damping \[N s/m\].
    pub c: f64,
    /// Free length \[m\] (> 0).
    pub l0: f64,
}

impl TranslationalSpringDamper {
    /// Between markers i and j.
    #[must_use]
    pub fn new(name: impl Into<String>, i: MarkerId, j: MarkerId, k: f64, c: f64, l0: f64) -> Self {
        Self {
            name: name.into(),
            markers: [i, j],
            k,
            c,
            l0,
        }
    }
}

impl ForceElement for TranslationalSpringDamper {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn wrenches(&self, _t: f64, s: &[MarkerState], out: &mut [Wrench]) {
        let d = s[1].pose.p - s[0].pose.p;
        let l = d.norm().max(1e-12);
        let u = d / l;
        let ld = (s[1].vel - s[0].vel).dot(&u);
        let f = u * (self.k * (l - self.l0) + self.c * ld);
        out[0] = Wrench {
            force: f,
            torque: V3::zeros(),
        };
        out[1] = Wrench {
            force: -f,
            torque: V3::zeros(),
        };
    }
}

/// Six-component linear bushing: relative translation of j in marker i
/// axes `δ = R_iᵀ (p_j − p_i)` and relative rotation vector
/// `θ = log(R_iᵀ R_j)`, with diagonal stiffness and damping per component.
#[derive(Debug, Clone, PartialEq)]
pub struct Bushing {
    name: String,
    markers: [MarkerId; 2],
    /// Stiffness (x, y, z \[N/m\], rx, ry, rz \[N m/rad\]), marker i axes.
    pub k: [f64; 6],
    /// Damping (x, y, z \[N s/m\], rx, ry, rz \[N m s/rad\]), marker i axes.
    pub c: [f64; 6],
}

impl Bushing {
    /// Between markers i and j.
    #[must_use]
    pub fn new(
        name: impl Into<String>,
        i: MarkerId,
        j: MarkerId,
        k: [f64; 6],
        c: [f64; 6],
    ) -> Self {
        Self {
            name: name.into(),
            markers: [i, j],
            k,
            c,
        }
    }
}

impl ForceElement for Bushing {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn wrenches(&self, _t: f64, s: &[MarkerState], out: &mut [Wrench]) {
        let ri = s[0].pose.r;
        let d = s[1].pose.p - s[0].pose.p;
        let delta = ri.transpose() * d;
        let theta = crate::rotation::log_so3(&(ri.transpose() * s[1].pose.r));
        // Relative velocities in marker i axes (ω_i × d is the frame-motion part).
        let ddot = ri.transpose() * (s[1].vel - s[0].vel - s[0].omega.cross(&d));
        let w = ri.transpose() * (s[1].omega - s[0].omega);
        let mut fl = V3::zeros();
        let mut tl = V3::zeros();
        for k in 0..3 {
            fl[k] = self.k[k] * delta[k] + self.c[k] * ddot[k];
            tl[k] = self.k[k + 3] * theta[k] + self.c[k + 3] * w[k];
        }
        let fj = -(ri * fl);
        let tj = -(ri * tl);
        out[1] = Wrench {
            force: fj,
            torque: tj,
        };
        out[0] = Wrench {
            force: -fj,
            torque: -tj - d.cross(&fj),
        };
    }
}

/// Regularised Coulomb friction torque about marker i's z axis, opposing
/// the relative rate ω = (ω_j − ω_i)·z_i:
/// `T = −(T_c + (T_s − T_c) exp(−(ω/ω_s)²)) tanh(ω/ω_reg)` on j, opposite on i.
/// With `T_s = T_c` it is plain regularised Coulomb friction.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionTorque {
    name: String,
    markers: [MarkerId; 2],
    /// Kinetic (Coulomb) torque \[N m\].
    pub coulomb: f64,
    /// Static (break-away) torque \[N m\].
    pub stat: f64,
    /// Stribeck rate \[rad/s\].
    pub stribeck_rate: f64,
    /// Regularisation rate \[rad/s\].
    pub reg_rate: f64,
}

impl FrictionTorque {
    /// Coulomb friction `coulomb` regularised over `reg_rate`.
    #[must_use]
    pub fn new(
        name: impl Into<String>,
        i: MarkerId,
        j: MarkerId,
        coulomb: f64,
        reg_rate: f64,
    ) -> Self {
        Self {
            name: name.into(),
            markers: [i, j],
            coulomb,
            stat: coulomb,
            stribeck_rate: 1.0,
            reg_rate,
        }
    }
    /// With a static peak `stat` decaying over `stribeck_rate`.
    #[must_use]
    pub fn with_static(mut self, stat: f64, stribeck_rate: f64) -> Self {
        self.stat = stat;
        self.stribeck_rate = stribeck_rate;
        self
    }
    /// Friction torque magnitude law at relative rate `w` (signed).
    pub fn torque_at(&self, w: f64) -> f64 {
        let peak =
            self.coulomb + (self.stat - self.coulomb) * (-(w / self.stribeck_rate).powi(2)).exp();
        -peak * (w / self.reg_rate).tanh()
    }
}

impl ForceElement for FrictionTorque {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn wrenches(&self, _t: f64, s: &[MarkerState], out: &mut [Wrench]) {
        let (_, w, z) = twist(&s[0], &s[1]);
        let tq = z * self.torque_at(w);
        out[1] = Wrench {
            force: V3::zeros(),
            torque: tq,
        };
        out[0] = Wrench {
            force: V3::zeros(),
            torque: -tq,
        };
    }
}

/// Road load on a wheel marker (rotation about its z axis, rolling radius
/// `radius`): road speed `u = ω R`, resistance
/// `F = f0 tanh(u/u_reg) + f1 u + f2 u |u|` (rolling resistance
/// `f0 = c_rr m g`, plus viscous and aerodynamic terms); torque `−F R z`.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadLoad {
    name: String,
    markers: [MarkerId; 1],
    /// Rolling radius \[m\].
    pub radius: f64,
    /// Constant (rolling) term \[N\].
    pub f0: f64,
    /// Linear term \[N s/m\].
    pub f1: f64,
    /// Quadratic term \[N s²/m²\].
    pub f2: f64,
    /// Regularisation speed of the rolling term \[m/s\].
    pub u_reg: f64,
}

impl RoadLoad {
    /// Rolling resistance `c_rr · mass · g` only.
    #[must_use]
    pub fn rolling(
        name: impl Into<String>,
        wheel: MarkerId,
        radius: f64,
        c_rr: f64,
        mass: f64,
        g: f64,
    ) -> Self {
        Self {
            name: name.into(),
            markers: [wheel],
            radius,
            f0: c_rr * mass * g,
            f1: 0.0,
            f2: 0.0,
            u_reg: 0.01,
        }
    }
}

impl ForceElement for RoadLoad {
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn wrenches(&self, _t: f64, s: &[MarkerState], out: &mut [Wrench]) {
        let z = s[0].pose.axis(2);
        let u = s[0].omega.dot(&z) * self.radius;
        let f = self.f0 * (u / self.u_reg).tanh() + self.f1 * u + self.f2 * u * u.abs();
        out[0] = Wrench {
            force: V3::zeros(),
            torque: -z * (f * self.radius),
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Reference: the law of RotationalSpringDamper by hand. b = 0.2 rad,
    // k = 100, k3 = 1e4, c = 3: inside |θ| ≤ 0.1 no torque (damping too);
    // at θ = 0.3, θ̇ = 2: d = 0.2, T = 100·0.2 + 1e4·0.008 + 3·2 = 106,
    // ∂T/∂θ = 100 + 3·1e4·0.04 = 1300; at θ = −0.3 the odd image −94 + 6.
    // Without lash and cubic the linear law k θ + c θ̇ is evaluated as such
    // (bit for bit).
    #[test]
    fn lash_and_cubic_law() {
        let s = RotationalSpringDamper::new("s", MarkerId(0), MarkerId(1), 100.0, 3.0)
            .with_lash_cubic(0.2, 1e4);
        assert_eq!(s.torque_law(0.05, 7.0), (0.0, 0.0, 0.0));
        assert_eq!(s.torque_law(-0.1, 7.0), (0.0, 0.0, 0.0));
        let (t, dt, dc) = s.torque_law(0.3, 2.0);
        assert!((t - 106.0).abs() < 1e-12 && (dt - 1300.0).abs() < 1e-9 && dc == 3.0);
        let (t, _, _) = s.torque_law(-0.3, 2.0);
        assert!((t - (-100.0 + 6.0)).abs() < 1e-12, "{t}");
        let lin = RotationalSpringDamper::new("l", MarkerId(0), MarkerId(1), 21088.2, 0.7);
        let (th, thd) = (0.0123456789, -3.21);
        assert_eq!(lin.torque_law(th, thd).0, 21088.2 * th + 0.7 * thd);
        // Cubic without lash: damping everywhere, d = θ.
        let cub = RotationalSpringDamper::new("c", MarkerId(0), MarkerId(1), 100.0, 3.0)
            .with_lash_cubic(0.0, 1e4);
        assert!((cub.torque_law(0.0, 2.0).0 - 6.0).abs() < 1e-15);
    }
}
