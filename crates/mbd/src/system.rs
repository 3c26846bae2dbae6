//! The multibody system: rigid bodies, markers, constraints and force
//! elements, assembled into a [`Dae`].
//!
//! Body coordinates (SO(3) × R³): configuration `[x (3), quaternion (4)]`
//! with `x` the centre of mass in world, velocity `[ẋ world (3), Ω body (3)]`.
//! Tangent update `x ← x + δx`, `R ← R exp(δθ̂)` (δθ body frame). Equations
//! per body: `m ẍ = f`, `J Ω̇ + Ω × J Ω = τ_body`, so the mass matrix is
//! constant; the gyroscopic damping `Ω̂ J − (JΩ)^` enters the Newton
//! matrix exactly.

use std::cell::RefCell;
use std::collections::HashSet;

use crate::constraint::{
    Constraint, ConstraintEval, Coupler, Joint, JointKind, MAX_EQ, MAX_MARKERS,
};
use crate::dae::{Dae, DaePoint, DaeSizes, MatrixFactors};
use crate::error::{MbdError, Result};
use crate::force::{ForceElement, Wrench, MAX_FORCE_MARKERS};
use crate::marker::{BodyMarker, GroundMarker, MarkerId, MarkerKinematics, MarkerState, Pose};
use crate::rotation::{exp_so3, skew, Quat, M3, V3};
use crate::sparse::Stamp;

/// Index of a body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct BodyId(pub usize);

/// Index of a constraint (joint, driver or coupler).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct ConstraintId(pub usize);

/// A rigid body, its reference frame at the centre of mass.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBody {
    /// Unique name.
    pub name: String,
    /// Mass \[kg\].
    pub mass: f64,
    /// Inertia tensor about the centre of mass, body axes \[kg m²\].
    pub inertia: M3,
    /// Initial centre-of-mass position, world \[m\].
    pub position: V3,
    /// Initial orientation (body → world).
    pub orientation: Quat,
    /// Initial velocity of the centre of mass, world \[m/s\].
    pub velocity: V3,
    /// Initial angular velocity, body axes \[rad/s\].
    pub omega_local: V3,
}

impl RigidBody {
    /// A body at rest at the origin with principal inertias `(ixx, iyy, izz)`.
    #[must_use]
    pub fn new(name: impl Into<String>, mass: f64, inertia_diag: [f64; 3]) -> Self {
        Self {
            name: name.into(),
            mass,
            inertia: M3::from_diagonal(&V3::from(inertia_diag)),
            position: V3::zeros(),
            orientation: Quat::identity(),
            velocity: V3::zeros(),
            omega_local: V3::zeros(),
        }
    }
    /// Sets the initial pose.
    #[must_use]
    pub fn at(mut self, position: V3, orientation: Quat) -> Self {
        self.position = position;
        self.orientation = orientation;
        self
    }
    /// Sets the initial velocities.
    #[must_use]
    pub fn moving(mut self, velocity: V3, omega_local: V3) -> Self {
        self.velocity = velocity;
        self.omega_local = omega_local;
        self
    }
}

#[derive(Debug)]
struct ConstraintSlot {
    c: Box<dyn Constraint>,
    active: [bool; MAX_EQ],
    rows: [usize; MAX_EQ],
}

/// A multibody system.
#[derive(Debug)]
pub struct System {
    gravity: V3,
    bodies: Vec<RigidBody>,
    markers: Vec<Box<dyn MarkerKinematics>>,
    constraints: Vec<ConstraintSlot>,
    forces: Vec<Box<dyn ForceElement>>,
    names: HashSet<String>,
    n_c: usize,
    scratch: RefCell<Vec<f64>>,
}

fn body_v(v: &[f64], o: usize) -> (V3, V3) {
    (
        V3::new(v[o], v[o + 1], v[o + 2]),
        V3::new(v[o + 3], v[o + 4], v[o + 5]),
    )
}

impl System {
    /// An empty system with gravity `gravity` (world, m/s²).
    #[must_use]
    pub fn new(gravity: V3) -> Self {
        Self {
            gravity,
            bodies: Vec::new(),
            markers: Vec::new(),
            constraints: Vec::new(),
            forces: Vec::new(),
            names: HashSet::new(),
            n_c: 0,
            scratch: RefCell::new(Vec::new()),
        }
    }

    fn claim(&mut self, name: &str) -> Result<()> {
        if !self.names.insert(name.to_string()) {
            return Err(MbdError::DuplicateName { name: name.into() });
        }
        Ok(())
    }

    /// Adds a rigid body.
    pub fn add_body(&mut self, body: RigidBody) -> Result<BodyId> {
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !positive(body.mass)
            || !body
                .inertia
                .symmetric_eigenvalues()
                .iter()
                .all(|&x| positive(x))
        {
            return Err(MbdError::InvalidParameter {
                name: format!("{}.mass/inertia", body.name),
                value: body.mass,
                reason: "mass and principal inertias must be positive",
            });
        }
        self.claim(&body.name)?;
        self.bodies.push(body);
        Ok(BodyId(self.bodies.len() - 1))
    }

    /// A marker fixed in the world.
    pub fn ground_marker(&mut self, p: V3, orientation: Quat) -> MarkerId {
        self.markers.push(Box::new(GroundMarker {
            pose: Pose::new(p, orientation),
        }));
        MarkerId(self.markers.len() - 1)
    }

    /// A marker on `body` at `p_local` (body frame, from the centre of mass)
    /// with orientation `r_local` relative to the body axes.
    pub fn body_marker(&mut self, body: BodyId, p_local: V3, r_local: Quat) -> Result<MarkerId> {
        if body.0 >= self.bodies.len() {
            return Err(MbdError::UnknownReference {
                item: "marker".into(),
                kind: "body",
                index: body.0,
            });
        }
        self.markers.push(Box::new(BodyMarker {
            body: body.0,
            q_offset: 7 * body.0,
            v_offset: 6 * body.0,
            p_local,
            r_local: r_local.to_rotation_matrix().into_inner(),
        }));
        Ok(MarkerId(self.markers.len() - 1))
    }

    /// A marker on `body` placed at the world pose `(p, orientation)` of the
    /// body's initial configuration.
    pub fn body_marker_world(
        &mut self,
        body: BodyId,
        p: V3,
        orientation: Quat,
    ) -> Result<MarkerId> {
        let b = self.bodies.get(body.0).ok_or(MbdError::UnknownReference {
            item: "marker".into(),
            kind: "body",
            index: body.0,
        })?;
        let inv = b.orientation.inverse();
        let p_local = inv * (p - b.position);
        let r_local = inv * orientation;
        self.body_marker(body, p_local, r_local)
    }

    fn check_markers(&self, name: &str, ms: &[MarkerId]) -> Result<()> {
        for m in ms {
            if m.0 >= self.markers.len() {
                return Err(MbdError::UnknownReference {
                    item: name.into(),
                    kind: "marker",
                    index: m.0,
                });
            }
        }
        Ok(())
    }

    /// Adds a constraint.
    pub fn add_constraint(&mut self, c: Box<dyn Constraint>) -> Result<ConstraintId> {
        if c.n_eq() > MAX_EQ || c.markers().len() > MAX_MARKERS {
            return Err(MbdError::Dimension {
                what: "constraint equations/markers",
                expected: MAX_EQ,
                got: c.n_eq(),
            });
        }
        self.check_markers(c.name(), c.markers())?;
        self.claim(c.name())?;
        let mut active = [false; MAX_EQ];
        active[..c.n_eq()].iter_mut().for_each(|a| *a = true);
        self.constraints.push(ConstraintSlot {
            c,
            active,
            rows: [usize::MAX; MAX_EQ],
        });
        self.number_rows();
        Ok(ConstraintId(self.constraints.len() - 1))
    }

    /// Adds a joint of the library.
    pub fn add_joint(
        &mut self,
        name: &str,
        kind: JointKind,
        i: MarkerId,
        j: MarkerId,
    ) -> Result<ConstraintId> {
        self.add_constraint(Box::new(Joint::new(name, kind, i, j)))
    }

    /// Couples revolute joint a (markers `a`) to b: `θ_b = ratio θ_a`,
    /// measured from the initial configuration.
    pub fn add_coupler(
        &mut self,
        name: &str,
        a: [MarkerId; 2],
        b: [MarkerId; 2],
        ratio: f64,
    ) -> Result<ConstraintId> {
        self.check_markers(name, &[a[0], a[1], b[0], b[1]])?;
        let (q, _) = self.initial_state();
        let poses: Vec<Pose> = [a[0], a[1], b[0], b[1]]
            .iter()
            .map(|m| self.markers[m.0].pose(&q))
            .collect();
        let mut probe = Coupler::new(name, a, b, ratio, 0.0);
        let [ta, tb] = probe.angles(&poses);
        probe = Coupler::new(name, a, b, ratio, tb - ratio * ta);
        probe.set_reference(ta, tb);
        self.add_constraint(Box::new(probe))
    }

    /// Adds a force element.
    pub fn add_force(&mut self, f: Box<dyn ForceElement>) -> Result<usize> {
        if f.markers().len() > MAX_FORCE_MARKERS {
            return Err(MbdError::Dimension {
                what: "force element markers",
                expected: MAX_FORCE_MARKERS,
                got: f.markers().len(),
            });
        }
        self.check_markers(f.name(), f.markers())?;
        self.claim(f.name())?;
        self.forces.push(f);
        Ok(self.forces.len() - 1)
    }

    fn number_rows(&mut self) {
        let mut row = 0;
        for s in &mut self.constraints {
            for k in 0..s.c.n_eq() {
                if s.active[k] {
                    s.rows[k] = row;
                    row += 1;
                } else {
                    s.rows[k] = usize::MAX;
                }
            }
        }
        self.n_c = row;
    }

    /// Switches equation `eq` of constraint `c` off (a redundant equation
    /// found by [`crate::assembly::rank_check`]) or back on.
    pub fn set_equation_active(&mut self, c: ConstraintId, eq: usize, active: bool) -> Result<()> {
        let s = self
            .constraints
            .get_mut(c.0)
            .ok_or(MbdError::UnknownReference {
                item: "set_equation_active".into(),
                kind: "constraint",
                index: c.0,
            })?;
        if eq >= s.c.n_eq() {
            return Err(MbdError::UnknownReference {
                item: s.c.name().to_string(),
                kind: "equation",
                index: eq,
            });
        }
        s.active[eq] = active;
        self.number_rows();
        Ok(())
    }

    /// `(constraint, equation)` of every active row, in row order.
    pub fn row_owners(&self) -> Vec<(ConstraintId, usize)> {
        let mut out = Vec::with_capacity(self.n_c);
        for (ci, s) in self.constraints.iter().enumerate() {
            for k in 0..s.c.n_eq() {
                if s.active[k] {
                    out.push((ConstraintId(ci), k));
                }
            }
        }
        out
    }

    /// Name of constraint `c` and label of its equation `eq`.
    pub fn equation_name(&self, c: ConstraintId, eq: usize) -> (&str, &'static str) {
        let s = &self.constraints[c.0];
        (s.c.name(), s.c.equation_label(eq))
    }

    /// Number of bodies.
    pub fn n_bodies(&self) -> usize {
        self.bodies.len()
    }

    /// Body data.
    pub fn body(&self, b: BodyId) -> &RigidBody {
        &self.bodies[b.0]
    }

    /// Configuration and velocity from the bodies' initial data.
    pub fn initial_state(&self) -> (Vec<f64>, Vec<f64>) {
        let mut q = vec![0.0; 7 * self.bodies.len()];
        let mut v = vec![0.0; 6 * self.bodies.len()];
        for (i, b) in self.bodies.iter().enumerate() {
            q[7 * i..7 * i + 3].copy_from_slice(b.position.as_slice());
            let c = b.orientation.quaternion().coords; // (i, j, k, w)
            q[7 * i + 3] = c[3];
            q[7 * i + 4] = c[0];
            q[7 * i + 5] = c[1];
            q[7 * i + 6] = c[2];
            v[6 * i..6 * i + 3].copy_from_slice(b.velocity.as_slice());
            v[6 * i + 3..6 * i + 6].copy_from_slice(b.omega_local.as_slice());
        }
        (q, v)
    }

    /// Orientation of body `b` in `q`.
    pub fn body_rotation(&self, b: BodyId, q: &[f64]) -> M3 {
        crate::marker::body_rotation(q, 7 * b.0)
    }

    /// State of marker `m`.
    pub fn marker_state(&self, m: MarkerId, q: &[f64], v: &[f64]) -> MarkerState {
        self.markers[m.0].state(q, v)
    }

    /// Kinetic energy ½ Σ (m |ẋ|² + Ωᵀ J Ω) \[J\].
    pub fn kinetic_energy(&self, v: &[f64]) -> f64 {
        self.bodies
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let (xd, om) = body_v(v, 6 * i);
                0.5 * (b.mass * xd.norm_squared() + om.dot(&(b.inertia * om)))
            })
            .sum()
    }

    /// Total angular momentum about the world origin, world axes \[N m s\].
    pub fn angular_momentum(&self, q: &[f64], v: &[f64]) -> V3 {
        let mut h = V3::zeros();
        for (i, b) in self.bodies.iter().enumerate() {
            let (xd, om) = body_v(v, 6 * i);
            let r = crate::marker::body_rotation(q, 7 * i);
            let x = V3::new(q[7 * i], q[7 * i + 1], q[7 * i + 2]);
            h += r * (b.inertia * om) + x.cross(&(xd * b.mass));
        }
        h
    }

    fn poses(&self, q: &[f64], ms: &[MarkerId], out: &mut [Pose; MAX_MARKERS]) {
        for (k, m) in ms.iter().enumerate() {
            out[k] = self.markers[m.0].pose(q);
        }
    }

    /// Adds `λ_c Φ_c,q` of constraint slot `s` (generalised constraint force
    /// of its active rows) into `out` via `emit(dof, value)`.
    fn constraint_force(
        &self,
        s: &ConstraintSlot,
        t: f64,
        q: &[f64],
        lambda: &[f64],
        emit: &mut dyn FnMut(usize, f64),
    ) {
        let ms = s.c.markers();
        let mut poses = [Pose::identity(); MAX_MARKERS];
        self.poses(q, ms, &mut poses);
        let mut ev = ConstraintEval::default();
        s.c.evaluate(t, &poses[..ms.len()], &mut ev);
        for (mi, m) in ms.iter().enumerate() {
            let mk = &self.markers[m.0];
            for kc in 0..mk.n_columns() {
                let col = mk.column(q, kc);
                let mut val = 0.0;
                for e in 0..s.c.n_eq() {
                    if s.active[e] {
                        let g = &ev.grad[e][mi];
                        val += lambda[s.rows[e]] * (g.dp.dot(&col.lin) + g.dphi.dot(&col.ang));
                    }
                }
                emit(col.dof, val);
            }
        }
    }

    fn retract_body(q: &mut [f64], body: usize, dv: &[f64; 6]) {
        let o = 7 * body;
        for k in 0..3 {
            q[o + k] += dv[k];
        }
        let quat = Quat::new_normalize(nalgebra::Quaternion::new(
            q[o + 3],
            q[o + 4],
            q[o + 5],
            q[o + 6],
        ));
        let nq = (quat * exp_so3(&V3::new(dv[3], dv[4], dv[5]))).into_inner();
        let n = nq.norm();
        q[o + 3] = nq.w / n;
        q[o + 4] = nq.i / n;
        q[o + 5] = nq.j / n;
        q[o + 6] = nq.k / n;
    }

    /// Unique bodies of a marker list (≤ MAX_MARKERS), in first-seen order.
    fn unique_bodies(&self, ms: &[MarkerId]) -> ([usize; MAX_MARKERS], usize) {
        let mut ub = [usize::MAX; MAX_MARKERS];
        let mut n = 0;
        for m in ms {
            if let Some(b) = self.markers[m.0].body() {
                if !ub[..n].contains(&b) {
                    ub[n] = b;
                    n += 1;
                }
            }
        }
        (ub, n)
    }
}

impl Dae for System {
    fn sizes(&self) -> DaeSizes {
        DaeSizes {
            n_q: 7 * self.bodies.len(),
            n_v: 6 * self.bodies.len(),
            n_c: self.n_c,
        }
    }

    fn retract_into(&self, q: &[f64], dv: &[f64], q_out: &mut [f64]) {
        q_out.copy_from_slice(q);
        for i in 0..self.bodies.len() {
            let mut d = [0.0; 6];
            d.copy_from_slice(&dv[6 * i..6 * i + 6]);
            Self::retract_body(q_out, i, &d);
        }
    }

    fn residual_into(&self, x: &DaePoint<'_>, r: &mut [f64]) {
        let (t, q, v, vdot, lambda) = (x.t, x.q, x.v, x.vdot, x.lambda);
        for (i, b) in self.bodies.iter().enumerate() {
            let o = 6 * i;
            let (a, wd) = body_v(vdot, o);
            let (_, w) = body_v(v, o);
            let fl = a * b.mass - self.gravity * b.mass;
            let jw = b.inertia * w;
            let fr = b.inertia * wd + w.cross(&jw);
            r[o..o + 3].copy_from_slice(fl.as_slice());
            r[o + 3..o + 6].copy_from_slice(fr.as_slice());
        }
        let mut states = [MarkerState {
            pose: Pose::identity(),
            vel: V3::zeros(),
            omega: V3::zeros(),
        }; MAX_FORCE_MARKERS];
        let mut w = [Wrench::default(); MAX_FORCE_MARKERS];
        for f in &self.forces {
            let ms = f.markers();
            for (k, m) in ms.iter().enumerate() {
                states[k] = self.markers[m.0].state(q, v);
            }
            f.wrenches(t, &states[..ms.len()], &mut w[..ms.len()]);
            for (k, m) in ms.iter().enumerate() {
                let mk = &self.markers[m.0];
                for kc in 0..mk.n_columns() {
                    let col = mk.column(q, kc);
                    r[col.dof] -= col.lin.dot(&w[k].force) + col.ang.dot(&w[k].torque);
                }
            }
        }
        for s in &self.constraints {
            self.constraint_force(s, t, q, lambda, &mut |dof, val| r[dof] += val);
        }
    }

    fn constraints_into(&self, t: f64, q: &[f64], phi: &mut [f64]) {
        let mut poses = [Pose::identity(); MAX_MARKERS];
        let mut ev = ConstraintEval::default();
        for s in &self.constraints {
            let ms = s.c.markers();
            self.poses(q, ms, &mut poses);
            s.c.evaluate(t, &poses[..ms.len()], &mut ev);
            for e in 0..s.c.n_eq() {
                if s.active[e] {
                    phi[s.rows[e]] = ev.phi[e];
                }
            }
        }
    }

    fn constraint_rate_into(&self, t: f64, q: &[f64], phi_t: &mut [f64]) {
        let mut poses = [Pose::identity(); MAX_MARKERS];
        let mut ev = ConstraintEval::default();
        for s in &self.constraints {
            let ms = s.c.markers();
            self.poses(q, ms, &mut poses);
            s.c.evaluate(t, &poses[..ms.len()], &mut ev);
            for e in 0..s.c.n_eq() {
                if s.active[e] {
                    phi_t[s.rows[e]] = ev.phi_t[e];
                }
            }
        }
    }

    fn tangent_matrix(&self, x: &DaePoint<'_>, f: MatrixFactors, stamp: &mut Stamp) {
        let (t, q, v, lambda) = (x.t, x.q, x.v, x.lambda);
        // Bodies: f.mass · diag(m I, J) + f.damping · gyroscopic.
        for (i, b) in self.bodies.iter().enumerate() {
            let o = 6 * i;
            let (_, w) = body_v(v, o);
            let g = skew(&w) * b.inertia - skew(&(b.inertia * w));
            for c in 0..6 {
                for rr in 0..6 {
                    let val = match (rr < 3, c < 3) {
                        (true, true) if rr == c => f.mass * b.mass,
                        (false, false) => {
                            f.mass * b.inertia[(rr - 3, c - 3)] + f.damping * g[(rr - 3, c - 3)]
                        }
                        _ => 0.0,
                    };
                    stamp.add(o + rr, o + c, val);
                }
            }
        }
        // Force elements: Jᵀ (c_k K + c_c C) J.
        let mut states = [MarkerState {
            pose: Pose::identity(),
            vel: V3::zeros(),
            omega: V3::zeros(),
        }; MAX_FORCE_MARKERS];
        let mut kmat = [0.0; 36 * MAX_FORCE_MARKERS * MAX_FORCE_MARKERS];
        let recording = stamp.is_recording();
        for fe in &self.forces {
            let ms = fe.markers();
            let m = ms.len();
            let n = 6 * m;
            if !recording {
                for (k, mk) in ms.iter().enumerate() {
                    states[k] = self.markers[mk.0].state(q, v);
                }
                fe.jacobian(t, &states[..m], f.stiffness, f.damping, &mut kmat[..n * n]);
            }
            for (a, ma) in ms.iter().enumerate() {
                let mka = &self.markers[ma.0];
                for ka in 0..mka.n_columns() {
                    let ca = mka.column(q, ka);
                    for (b, mb) in ms.iter().enumerate() {
                        let mkb = &self.markers[mb.0];
                        for kb in 0..mkb.n_columns() {
                            let cb = mkb.column(q, kb);
                            let mut val = 0.0;
                            if !recording {
                                for rr in 0..6 {
                                    let ja = if rr < 3 { ca.lin[rr] } else { ca.ang[rr - 3] };
                                    if ja == 0.0 {
                                        continue;
                                    }
                                    for cc in 0..6 {
                                        let jb = if cc < 3 { cb.lin[cc] } else { cb.ang[cc - 3] };
                                        val += ja * kmat[(6 * a + rr) * n + 6 * b + cc] * jb;
                                    }
                                }
                            }
                            stamp.add(ca.dof, cb.dof, val);
                        }
                    }
                }
            }
        }
        // Constraints: geometric stiffness ∂(Φ_qᵀ λ)/∂q by central
        // differences over the bodies each constraint touches.
        let mut scratch = self.scratch.borrow_mut();
        if scratch.len() != q.len() {
            scratch.resize(q.len(), 0.0);
        }
        scratch.copy_from_slice(q);
        for s in &self.constraints {
            let (ub, nb) = self.unique_bodies(s.c.markers());
            let do_fd = !recording && f.stiffness != 0.0;
            let mut kloc = [[0.0; 6 * MAX_MARKERS]; 6 * MAX_MARKERS];
            if do_fd {
                for jb in 0..nb {
                    let body = ub[jb];
                    for c in 0..6 {
                        let h = if c < 3 {
                            1e-7 * (1.0
                                + q[7 * body..7 * body + 3]
                                    .iter()
                                    .fold(0.0f64, |m, x| m.max(x.abs())))
                        } else {
                            1e-7
                        };
                        let mut gp = [0.0; 6 * MAX_MARKERS];
                        let mut gm = [0.0; 6 * MAX_MARKERS];
                        for (sign, g) in [(1.0, &mut gp), (-1.0, &mut gm)] {
                            let mut d = [0.0; 6];
                            d[c] = sign * h;
                            Self::retract_body(&mut scratch, body, &d);
                            self.constraint_force(s, t, &scratch, lambda, &mut |dof, val| {
                                let bi = dof / 6;
                                if let Some(pos) = ub[..nb].iter().position(|&x| x == bi) {
                                    g[6 * pos + dof % 6] += val;
                                }
                            });
                            scratch[7 * body..7 * body + 7]
                                .copy_from_slice(&q[7 * body..7 * body + 7]);
                        }
                        for rr in 0..6 * nb {
                            kloc[rr][6 * jb + c] = (gp[rr] - gm[rr]) / (2.0 * h);
                        }
                    }
                }
            }
            for ja in 0..nb {
                for jc in 0..nb {
                    for rr in 0..6 {
                        for cc in 0..6 {
                            stamp.add(
                                6 * ub[ja] + rr,
                                6 * ub[jc] + cc,
                                f.stiffness * kloc[6 * ja + rr][6 * jc + cc],
                            );
                        }
                    }
                }
            }
        }
    }

    fn constraint_jacobian(&self, t: f64, q: &[f64], stamp: &mut Stamp) {
        let mut poses = [Pose::identity(); MAX_MARKERS];
        let mut ev = ConstraintEval::default();
        for s in &self.constraints {
            let ms = s.c.markers();
            self.poses(q, ms, &mut poses);
            s.c.evaluate(t, &poses[..ms.len()], &mut ev);
            for e in 0..s.c.n_eq() {
                if !s.active[e] {
                    continue;
                }
                for (mi, m) in ms.iter().enumerate() {
                    let mk = &self.markers[m.0];
                    let g = &ev.grad[e][mi];
                    for kc in 0..mk.n_columns() {
                        let col = mk.column(q, kc);
                        stamp.add(
                            s.rows[e],
                            col.dof,
                            g.dp.dot(&col.lin) + g.dphi.dot(&col.ang),
                        );
                    }
                }
            }
        }
    }

    fn step_accepted(&mut self, _t: f64, q: &[f64], _v: &[f64]) -> Result<()> {
        let mut poses = [Pose::identity(); MAX_MARKERS];
        for i in 0..self.constraints.len() {
            let n = self.constraints[i].c.markers().len();
            for (k, m) in self.constraints[i].c.markers().iter().enumerate() {
                poses[k] = self.markers[m.0].pose(q);
            }
            self.constraints[i].c.accept(&poses[..n]);
        }
        Ok(())
    }
}
