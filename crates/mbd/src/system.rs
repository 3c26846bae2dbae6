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
use crate::flexible::{FlexDyn, FlexNodeMarker, FlexState, FlexWork, FlexibleBody};
use crate::force::{ForceElement, Wrench, MAX_FORCE_MARKERS};
use crate::marker::{
    BodyMarker, GroundMarker, JacobianColumn, MarkerId, MarkerKinematics, MarkerState, Pose,
};
use crate::rotation::{exp_so3, skew, tangent_operator, Quat, M3, V3};
use crate::sparse::Stamp;

/// Index of a body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct BodyId(pub usize);

/// Index of a flexible body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct FlexBodyId(pub usize);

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

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SlotKind {
    Rigid(usize),
    Flex(usize),
}

/// Where a body's coordinates live in q and v (bodies in order of
/// addition, so adding a body never moves an earlier one).
#[derive(Debug, Clone, Copy)]
struct Slot {
    kind: SlotKind,
    q_off: usize,
    v_off: usize,
    n_q: usize,
    n_v: usize,
}

/// Scratch of the flexible-body evaluations (reused, never reallocated
/// once grown).
#[derive(Debug, Default)]
struct FlexScratch {
    work: FlexWork,
    mass: Vec<f64>,
    cmat: Vec<f64>,
    kmat: Vec<f64>,
    rp: Vec<f64>,
    rm: Vec<f64>,
    qb: Vec<f64>,
    vb: Vec<f64>,
}

/// Scratch of the constraint geometric stiffness.
#[derive(Debug, Default)]
struct GeoScratch {
    q: Vec<f64>,
    kloc: Vec<f64>,
    gp: Vec<f64>,
    gm: Vec<f64>,
}

/// Marker kinematics at one configuration, shared by every evaluation at
/// that configuration (residual, constraints, iteration matrix): each
/// marker's pose and Jacobian columns are computed once per q (one body
/// rotation per marker instead of one per column and element), the
/// constraint equations once per (t, q). Keyed on the bits of q (and t):
/// any change of q recomputes, so the entries cannot go stale; accepted
/// steps (which may change constraint state) clear the equations.
#[derive(Debug, Default)]
struct KinCache {
    /// The configuration the entries belong to.
    q: Vec<f64>,
    valid: bool,
    pose: Vec<Pose>,
    /// Columns of marker m: `cols[start[m]..start[m + 1]]`.
    start: Vec<usize>,
    cols: Vec<JacobianColumn>,
    /// Time of `evals` (valid with `evals_valid` at this q).
    evals_t: f64,
    evals_valid: bool,
    evals: Vec<ConstraintEval>,
}

impl KinCache {
    fn cols(&self, m: MarkerId) -> &[JacobianColumn] {
        &self.cols[self.start[m.0]..self.start[m.0 + 1]]
    }
    /// Marker state at velocity `v`: the pose and the twist `J v`.
    fn state(&self, m: MarkerId, v: &[f64]) -> MarkerState {
        let mut vel = V3::zeros();
        let mut omega = V3::zeros();
        for c in self.cols(m) {
            vel += c.lin * v[c.dof];
            omega += c.ang * v[c.dof];
        }
        MarkerState {
            pose: self.pose[m.0],
            vel,
            omega,
        }
    }
}

/// A multibody system.
#[derive(Debug)]
pub struct System {
    gravity: V3,
    bodies: Vec<RigidBody>,
    flex_init: Vec<FlexibleBody>,
    flex: Vec<FlexDyn>,
    slots: Vec<Slot>,
    rigid_slot: Vec<usize>,
    flex_slot: Vec<usize>,
    n_q: usize,
    n_v: usize,
    flex_scratch: RefCell<FlexScratch>,
    markers: Vec<Box<dyn MarkerKinematics>>,
    constraints: Vec<ConstraintSlot>,
    forces: Vec<Box<dyn ForceElement>>,
    names: HashSet<String>,
    n_c: usize,
    scratch: RefCell<GeoScratch>,
    kin: RefCell<KinCache>,
    flex_tangent_fd: bool,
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
            flex_init: Vec::new(),
            flex: Vec::new(),
            slots: Vec::new(),
            rigid_slot: Vec::new(),
            flex_slot: Vec::new(),
            n_q: 0,
            n_v: 0,
            flex_scratch: RefCell::new(FlexScratch::default()),
            markers: Vec::new(),
            constraints: Vec::new(),
            forces: Vec::new(),
            names: HashSet::new(),
            n_c: 0,
            scratch: RefCell::new(GeoScratch::default()),
            kin: RefCell::new(KinCache::default()),
            flex_tangent_fd: false,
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
        self.push_slot(SlotKind::Rigid(self.bodies.len() - 1), 7, 6);
        self.rigid_slot.push(self.slots.len() - 1);
        Ok(BodyId(self.bodies.len() - 1))
    }

    fn push_slot(&mut self, kind: SlotKind, n_q: usize, n_v: usize) {
        self.slots.push(Slot {
            kind,
            q_off: self.n_q,
            v_off: self.n_v,
            n_q,
            n_v,
        });
        self.n_q += n_q;
        self.n_v += n_v;
    }

    /// Adds a floating-frame flexible body (see [`crate::flexible`]).
    pub fn add_flexible_body(&mut self, body: FlexibleBody) -> Result<FlexBodyId> {
        let dynamics = FlexDyn::new(&body.data)?;
        let n = dynamics.n;
        if body.eta.len() != n || body.eta_dot.len() != n {
            return Err(MbdError::Dimension {
                what: "initial modal coordinates",
                expected: n,
                got: body.eta.len().min(body.eta_dot.len()),
            });
        }
        self.claim(&body.data.name)?;
        self.flex.push(dynamics);
        self.flex_init.push(body);
        self.push_slot(SlotKind::Flex(self.flex.len() - 1), 7 + n, 6 + n);
        self.flex_slot.push(self.slots.len() - 1);
        Ok(FlexBodyId(self.flex.len() - 1))
    }

    fn flex_check(&self, b: FlexBodyId) -> Result<&Slot> {
        self.flex_slot
            .get(b.0)
            .map(|&s| &self.slots[s])
            .ok_or(MbdError::UnknownReference {
                item: "marker".into(),
                kind: "flexible body",
                index: b.0,
            })
    }

    /// A marker fixed to the floating frame of flexible body `b` (it does not
    /// follow the deformation) at `p_local` with orientation `r_local`.
    pub fn flex_frame_marker(
        &mut self,
        b: FlexBodyId,
        p_local: V3,
        r_local: Quat,
    ) -> Result<MarkerId> {
        let slot = *self.flex_check(b)?;
        self.markers.push(Box::new(BodyMarker {
            body: self.flex_slot[b.0],
            q_offset: slot.q_off,
            v_offset: slot.v_off,
            p_local,
            r_local: r_local.to_rotation_matrix().into_inner(),
        }));
        Ok(MarkerId(self.markers.len() - 1))
    }

    /// A marker at interface node `node` of flexible body `b`, oriented
    /// `r_local` relative to the body axes in the undeformed state; it moves
    /// and turns with the node's deformation.
    pub fn flex_node_marker(
        &mut self,
        b: FlexBodyId,
        node: &str,
        r_local: Quat,
    ) -> Result<MarkerId> {
        let slot = *self.flex_check(b)?;
        let fb = &self.flex[b.0];
        let nd = fb
            .nodes
            .iter()
            .find(|x| x.name == node)
            .ok_or_else(|| MbdError::UnknownNode {
                body: fb.name.clone(),
                node: node.to_string(),
            })?;
        let marker = FlexNodeMarker {
            body: self.flex_slot[b.0],
            q_offset: slot.q_off,
            v_offset: slot.v_off,
            p0: V3::from(nd.position),
            phi_t: nd.shape.iter().map(|s| V3::new(s[0], s[1], s[2])).collect(),
            phi_r: nd.shape.iter().map(|s| V3::new(s[3], s[4], s[5])).collect(),
            r_local: r_local.to_rotation_matrix().into_inner(),
        };
        self.markers.push(Box::new(marker));
        Ok(MarkerId(self.markers.len() - 1))
    }

    /// Takes the velocity and configuration derivatives of the flexible
    /// bodies' inertia terms by central differences of their residuals
    /// (O(n³) per body) instead of the closed form (O(n²)): a reference for
    /// tests and benchmarks; the converged solution is the same.
    pub fn set_flexible_tangent_by_differences(&mut self, on: bool) {
        self.flex_tangent_fd = on;
    }

    /// Number of flexible bodies.
    pub fn n_flexible_bodies(&self) -> usize {
        self.flex.len()
    }

    /// Flexible body data as added.
    pub fn flexible_body(&self, b: FlexBodyId) -> &FlexibleBody {
        &self.flex_init[b.0]
    }

    /// `(q offset, v offset)` of rigid body `b`: its configuration is
    /// `q[qo..qo + 7]`, its velocity `v[vo..vo + 6]`.
    pub fn body_offsets(&self, b: BodyId) -> (usize, usize) {
        let s = &self.slots[self.rigid_slot[b.0]];
        (s.q_off, s.v_off)
    }

    /// `(q offset, v offset)` of flexible body `b`: `[x, quaternion, η]` at
    /// `q[qo..qo + 7 + n]`, `[ẋ, Ω, η̇]` at `v[vo..vo + 6 + n]`.
    pub fn flexible_body_offsets(&self, b: FlexBodyId) -> (usize, usize) {
        let s = &self.slots[self.flex_slot[b.0]];
        (s.q_off, s.v_off)
    }

    /// Modal coordinates η of flexible body `b` in `q`.
    pub fn modal_coordinates<'a>(&self, b: FlexBodyId, q: &'a [f64]) -> &'a [f64] {
        let s = &self.slots[self.flex_slot[b.0]];
        &q[s.q_off + 7..s.q_off + s.n_q]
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
        let slot = self.slots[self.rigid_slot[body.0]];
        self.markers.push(Box::new(BodyMarker {
            body: self.rigid_slot[body.0],
            q_offset: slot.q_off,
            v_offset: slot.v_off,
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
        self.kin.get_mut().evals_valid = false;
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

    /// Reaction wrenches of constraint `c` on each of its markers (world
    /// axes, torque about the marker origin), from the multipliers `lambda`
    /// of the whole system at `(t, q)`: marker m receives
    /// `−Σ_e λ_e (∂Φ_e/∂δp_m, ∂Φ_e/∂δφ_m)` over the active equations e, the
    /// force the constraint exerts to hold it \[N, N m\].
    pub fn constraint_reactions(
        &self,
        c: ConstraintId,
        t: f64,
        q: &[f64],
        lambda: &[f64],
    ) -> Vec<Wrench> {
        let s = &self.constraints[c.0];
        let ms = s.c.markers();
        let mut poses = [Pose::identity(); MAX_MARKERS];
        self.poses(q, ms, &mut poses);
        let mut ev = ConstraintEval::default();
        s.c.evaluate(t, &poses[..ms.len()], &mut ev);
        (0..ms.len())
            .map(|mi| {
                let mut w = Wrench::default();
                for e in 0..s.c.n_eq() {
                    if s.active[e] {
                        let l = lambda[s.rows[e]];
                        w.force -= ev.grad[e][mi].dp * l;
                        w.torque -= ev.grad[e][mi].dphi * l;
                    }
                }
                w
            })
            .collect()
    }

    /// Wrenches of force element `index` (as returned by
    /// [`System::add_force`]) on its markers at `(t, q, v)` \[N, N m\].
    pub fn force_wrenches(&self, index: usize, t: f64, q: &[f64], v: &[f64]) -> Vec<Wrench> {
        let f = &self.forces[index];
        let states: Vec<MarkerState> = f
            .markers()
            .iter()
            .map(|m| self.markers[m.0].state(q, v))
            .collect();
        let mut out = vec![Wrench::default(); states.len()];
        f.wrenches(t, &states, &mut out);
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
        let mut q = vec![0.0; self.n_q];
        let mut v = vec![0.0; self.n_v];
        let put = |q: &mut [f64], v: &mut [f64], s: &Slot, x: &V3, o: &Quat, xd: &V3, om: &V3| {
            let (qo, vo) = (s.q_off, s.v_off);
            q[qo..qo + 3].copy_from_slice(x.as_slice());
            let c = o.quaternion().coords; // (i, j, k, w)
            q[qo + 3] = c[3];
            q[qo + 4] = c[0];
            q[qo + 5] = c[1];
            q[qo + 6] = c[2];
            v[vo..vo + 3].copy_from_slice(xd.as_slice());
            v[vo + 3..vo + 6].copy_from_slice(om.as_slice());
        };
        for s in &self.slots {
            match s.kind {
                SlotKind::Rigid(i) => {
                    let b = &self.bodies[i];
                    put(
                        &mut q,
                        &mut v,
                        s,
                        &b.position,
                        &b.orientation,
                        &b.velocity,
                        &b.omega_local,
                    );
                }
                SlotKind::Flex(i) => {
                    let b = &self.flex_init[i];
                    put(
                        &mut q,
                        &mut v,
                        s,
                        &b.position,
                        &b.orientation,
                        &b.velocity,
                        &b.omega_local,
                    );
                    q[s.q_off + 7..s.q_off + s.n_q].copy_from_slice(&b.eta);
                    v[s.v_off + 6..s.v_off + s.n_v].copy_from_slice(&b.eta_dot);
                }
            }
        }
        (q, v)
    }

    /// Orientation of body `b` in `q`.
    pub fn body_rotation(&self, b: BodyId, q: &[f64]) -> M3 {
        crate::marker::body_rotation(q, self.slots[self.rigid_slot[b.0]].q_off)
    }

    /// Orientation of the floating frame of flexible body `b` in `q`.
    pub fn flexible_body_rotation(&self, b: FlexBodyId, q: &[f64]) -> M3 {
        crate::marker::body_rotation(q, self.slots[self.flex_slot[b.0]].q_off)
    }

    fn flex_state<'a>(&self, s: &Slot, q: &'a [f64], v: &'a [f64]) -> (V3, FlexState<'a>) {
        let (qo, vo) = (s.q_off, s.v_off);
        let (xd, om) = body_v(v, vo);
        (
            V3::new(q[qo], q[qo + 1], q[qo + 2]),
            FlexState {
                r: crate::marker::body_rotation(q, qo),
                eta: &q[qo + 7..qo + s.n_q],
                xd,
                om,
                etad: &v[vo + 6..vo + s.n_v],
            },
        )
    }

    /// Kinetic energy of all bodies, rigid and flexible \[J\].
    pub fn kinetic_energy_at(&self, q: &[f64], v: &[f64]) -> f64 {
        let mut e = self.kinetic_energy(v);
        let mut sc = self.flex_scratch.borrow_mut();
        let sc = &mut *sc;
        for s in &self.slots {
            if let SlotKind::Flex(i) = s.kind {
                let r = crate::marker::body_rotation(q, s.q_off);
                e += self.flex[i].kinetic_energy(
                    &r,
                    &q[s.q_off + 7..s.q_off + s.n_q],
                    &v[s.v_off..s.v_off + s.n_v],
                    &mut sc.work,
                    &mut sc.mass,
                );
            }
        }
        e
    }

    /// Strain energy ½ ηᵀ K η of the flexible bodies \[J\].
    pub fn strain_energy(&self, q: &[f64]) -> f64 {
        self.slots
            .iter()
            .filter_map(|s| match s.kind {
                SlotKind::Flex(i) => {
                    Some(self.flex[i].strain_energy(&q[s.q_off + 7..s.q_off + s.n_q]))
                }
                SlotKind::Rigid(_) => None,
            })
            .sum()
    }

    /// Total linear momentum, world axes \[N s\].
    pub fn linear_momentum(&self, q: &[f64], v: &[f64]) -> V3 {
        let mut p = V3::zeros();
        let mut sc = self.flex_scratch.borrow_mut();
        for s in &self.slots {
            match s.kind {
                SlotKind::Rigid(i) => p += body_v(v, s.v_off).0 * self.bodies[i].mass,
                SlotKind::Flex(i) => {
                    let (x, st) = self.flex_state(s, q, v);
                    p += self.flex[i].momentum(&x, &st, &mut sc.work).0;
                }
            }
        }
        p
    }

    /// State of marker `m`.
    pub fn marker_state(&self, m: MarkerId, q: &[f64], v: &[f64]) -> MarkerState {
        self.markers[m.0].state(q, v)
    }

    /// Kinetic energy of the rigid bodies, ½ Σ (m |ẋ|² + Ωᵀ J Ω) \[J\]
    /// (flexible bodies need the configuration: [`System::kinetic_energy_at`]).
    pub fn kinetic_energy(&self, v: &[f64]) -> f64 {
        self.slots
            .iter()
            .filter_map(|s| match s.kind {
                SlotKind::Rigid(i) => {
                    let b = &self.bodies[i];
                    let (xd, om) = body_v(v, s.v_off);
                    Some(0.5 * (b.mass * xd.norm_squared() + om.dot(&(b.inertia * om))))
                }
                SlotKind::Flex(_) => None,
            })
            .sum()
    }

    /// Total angular momentum about the world origin, world axes \[N m s\]
    /// (rigid and flexible bodies).
    pub fn angular_momentum(&self, q: &[f64], v: &[f64]) -> V3 {
        let mut h = V3::zeros();
        let mut sc = self.flex_scratch.borrow_mut();
        for s in &self.slots {
            match s.kind {
                SlotKind::Rigid(i) => {
                    let b = &self.bodies[i];
                    let (xd, om) = body_v(v, s.v_off);
                    let r = crate::marker::body_rotation(q, s.q_off);
                    let o = s.q_off;
                    let x = V3::new(q[o], q[o + 1], q[o + 2]);
                    h += r * (b.inertia * om) + x.cross(&(xd * b.mass));
                }
                SlotKind::Flex(i) => {
                    let (x, st) = self.flex_state(s, q, v);
                    h += self.flex[i].momentum(&x, &st, &mut sc.work).1;
                }
            }
        }
        h
    }

    /// The marker kinematics at `q` (recomputed when q differs from the
    /// cached one, bit for bit); with `t`, also the constraint equations at
    /// `(t, q)`. The caller must not re-enter while holding the guard.
    fn kinematics(&self, q: &[f64], t: Option<f64>) -> std::cell::RefMut<'_, KinCache> {
        let mut guard = self.kin.borrow_mut();
        let c = &mut *guard;
        let n = self.markers.len();
        if c.start.len() != n + 1 {
            c.start.clear();
            c.start.push(0);
            for mk in &self.markers {
                let last = *c.start.last().unwrap_or(&0);
                c.start.push(last + mk.n_columns());
            }
            let zero = JacobianColumn {
                dof: 0,
                lin: V3::zeros(),
                ang: V3::zeros(),
            };
            c.cols.clear();
            c.cols.resize(c.start[n], zero);
            c.pose.clear();
            c.pose.resize(n, Pose::identity());
            c.valid = false;
        }
        if !c.valid || c.q.as_slice() != q {
            c.q.clear();
            c.q.extend_from_slice(q);
            for (m, mk) in self.markers.iter().enumerate() {
                let (a, b) = (c.start[m], c.start[m + 1]);
                c.pose[m] = mk.pose_and_columns(q, &mut c.cols[a..b]);
            }
            c.valid = true;
            c.evals_valid = false;
        }
        if let Some(t) = t {
            if !c.evals_valid
                || c.evals_t.to_bits() != t.to_bits()
                || c.evals.len() != self.constraints.len()
            {
                c.evals
                    .resize(self.constraints.len(), ConstraintEval::default());
                let mut poses = [Pose::identity(); MAX_MARKERS];
                for (s, ev) in self.constraints.iter().zip(c.evals.iter_mut()) {
                    let ms = s.c.markers();
                    for (k, m) in ms.iter().enumerate() {
                        poses[k] = c.pose[m.0];
                    }
                    s.c.evaluate(t, &poses[..ms.len()], ev);
                }
                c.evals_t = t;
                c.evals_valid = true;
            }
        }
        guard
    }

    /// `λ_c Φ_c,q` of constraint slot `s` from its cached evaluation `ev`
    /// and the cached marker columns (see [`System::constraint_force`]).
    fn constraint_force_cached(
        &self,
        s: &ConstraintSlot,
        ev: &ConstraintEval,
        kc: &KinCache,
        lambda: &[f64],
        emit: &mut dyn FnMut(usize, f64),
    ) {
        for (mi, m) in s.c.markers().iter().enumerate() {
            for col in kc.cols(*m) {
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

    /// Frame part (position, quaternion) of a body at q offset `o`.
    fn retract_frame(q: &mut [f64], o: usize, dv: &[f64]) {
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

    /// Perturbs velocity-coordinate `c` of body slot `s` by `h` in `q`.
    fn perturb_slot(q: &mut [f64], s: &Slot, c: usize, h: f64) {
        if c < 6 {
            let mut d = [0.0; 6];
            d[c] = h;
            Self::retract_frame(q, s.q_off, &d);
        } else {
            q[s.q_off + 7 + (c - 6)] += h;
        }
    }

    /// Flexible body residual without the linear modal K η + D η̇.
    #[allow(clippy::too_many_arguments)]
    fn flex_residual_nl(
        &self,
        i: usize,
        s: &Slot,
        q: &[f64],
        v: &[f64],
        vdot: &[f64],
        work: &mut FlexWork,
        out: &mut [f64],
    ) {
        let (_, st) = self.flex_state(s, q, v);
        let (xdd, omd) = body_v(vdot, s.v_off);
        self.flex[i].residual_nonlinear(
            &self.gravity,
            &st,
            &xdd,
            &omd,
            &vdot[s.v_off + 6..s.v_off + s.n_v],
            work,
            out,
        );
    }

    /// Stamps the dense `(6 + n)²` block of flexible body `i`:
    /// `f.mass M + f.damping (C_nl + D) + f.stiffness (K_nl + K)` with the
    /// nonlinear parts in closed form (`FlexDyn::tangent_nonlinear`, cost
    /// O(n²)), or, after [`System::set_flexible_tangent_by_differences`], by
    /// central differences of the body residual over its own coordinates
    /// (cost O(n³)).
    fn flex_tangent(
        &self,
        i: usize,
        s: &Slot,
        x: &DaePoint<'_>,
        dv: Option<&[f64]>,
        f: MatrixFactors,
        stamp: &mut Stamp,
    ) {
        let nv = s.n_v;
        let fb = &self.flex[i];
        if stamp.is_recording() {
            for a in 0..nv {
                for b in 0..nv {
                    stamp.add(s.v_off + a, s.v_off + b, 0.0);
                }
            }
            return;
        }
        let mut guard = self.flex_scratch.borrow_mut();
        let sc = &mut *guard;
        sc.mass.resize(nv * nv, 0.0);
        sc.cmat.resize(nv * nv, 0.0);
        sc.kmat.resize(nv * nv, 0.0);
        sc.rp.resize(nv, 0.0);
        sc.rm.resize(nv, 0.0);
        let r = crate::marker::body_rotation(x.q, s.q_off);
        fb.mass_matrix(
            &r,
            &x.q[s.q_off + 7..s.q_off + s.n_q],
            &mut sc.work,
            &mut sc.mass,
        );
        sc.cmat.iter_mut().for_each(|c| *c = 0.0);
        sc.kmat.iter_mut().for_each(|c| *c = 0.0);
        if !self.flex_tangent_fd {
            let (_, st) = self.flex_state(s, x.q, x.v);
            let (xdd, omd) = body_v(x.vdot, s.v_off);
            fb.tangent_nonlinear(
                &self.gravity,
                &st,
                &xdd,
                &omd,
                &x.vdot[s.v_off + 6..s.v_off + s.n_v],
                &mut sc.work,
                &mut sc.cmat,
                &mut sc.kmat,
            );
        } else {
            // Local copies: only this body's slice is perturbed.
            sc.qb.clear();
            sc.qb.extend_from_slice(x.q);
            sc.vb.clear();
            sc.vb.extend_from_slice(x.v);
        }
        if self.flex_tangent_fd && f.damping != 0.0 {
            for c in 0..nv {
                let h = 1e-7 * (1.0 + x.v[s.v_off + c].abs());
                for sign in [1.0, -1.0] {
                    sc.vb[s.v_off + c] = x.v[s.v_off + c] + sign * h;
                    let out = if sign > 0.0 { &mut sc.rp } else { &mut sc.rm };
                    self.flex_residual_nl(i, s, x.q, &sc.vb, x.vdot, &mut sc.work, out);
                }
                sc.vb[s.v_off + c] = x.v[s.v_off + c];
                for a in 0..nv {
                    sc.cmat[a * nv + c] = (sc.rp[a] - sc.rm[a]) / (2.0 * h);
                }
            }
        }
        if self.flex_tangent_fd && f.stiffness != 0.0 {
            for c in 0..nv {
                let scale = if c < 3 {
                    1.0 + x.q[s.q_off..s.q_off + 3]
                        .iter()
                        .fold(0.0f64, |m, y| m.max(y.abs()))
                } else if c < 6 {
                    1.0
                } else {
                    1.0 + x.q[s.q_off + 1 + c].abs()
                };
                let h = 1e-7 * scale;
                for sign in [1.0, -1.0] {
                    Self::perturb_slot(&mut sc.qb, s, c, sign * h);
                    let out = if sign > 0.0 { &mut sc.rp } else { &mut sc.rm };
                    self.flex_residual_nl(i, s, &sc.qb, x.v, x.vdot, &mut sc.work, out);
                    sc.qb[s.q_off..s.q_off + s.n_q].copy_from_slice(&x.q[s.q_off..s.q_off + s.n_q]);
                }
                for a in 0..nv {
                    sc.kmat[a * nv + c] = (sc.rp[a] - sc.rm[a]) / (2.0 * h);
                }
            }
        }
        if f.stiffness != 0.0 {
            if let Some(tm) = Self::slot_tangent(s, dv) {
                for a in 0..nv {
                    let row = &mut sc.kmat[a * nv + 3..a * nv + 6];
                    let k = [row[0], row[1], row[2]];
                    for (c, out) in row.iter_mut().enumerate() {
                        *out = k[0] * tm[(0, c)] + k[1] * tm[(1, c)] + k[2] * tm[(2, c)];
                    }
                }
            }
        }
        for a in 0..nv {
            for b in 0..nv {
                let mut val = f.mass * sc.mass[a * nv + b]
                    + f.damping * sc.cmat[a * nv + b]
                    + f.stiffness * sc.kmat[a * nv + b];
                if a == b && a >= 6 {
                    val += f.damping * fb.d[a - 6] + f.stiffness * fb.k[a - 6];
                }
                stamp.add(s.v_off + a, s.v_off + b, val);
            }
        }
    }

    /// Tangent operator `T(dv_rot)` of slot `s` at increment `dv`, or
    /// `None` when the rotation increment is zero (T = I).
    fn slot_tangent(s: &Slot, dv: Option<&[f64]>) -> Option<M3> {
        let dv = dv?;
        let o = s.v_off;
        let psi = V3::new(dv[o + 3], dv[o + 4], dv[o + 5]);
        if psi == V3::zeros() {
            None
        } else {
            Some(tangent_operator(&psi))
        }
    }

    /// The rotational Jacobian columns of marker `mk` composed with the
    /// tangent operator of its body at increment `dv`: `(first rotational
    /// dof, [Σ_i col_i T_i0, Σ_i col_i T_i1, Σ_i col_i T_i2])`. `None` for
    /// ground markers, a zero rotation increment, or markers whose columns
    /// 3..6 are not their body's rotational coordinates in order.
    fn rotated_columns(
        &self,
        mk: &dyn MarkerKinematics,
        cols: &[JacobianColumn],
        dv: Option<&[f64]>,
    ) -> Option<(usize, [JacobianColumn; 3])> {
        let s = self.slots.get(mk.body()?)?;
        let t = Self::slot_tangent(s, dv)?;
        if cols.len() < 6 {
            return None;
        }
        let o = s.v_off + 3;
        let c = [cols[3], cols[4], cols[5]];
        if (0..3).any(|i| c[i].dof != o + i) {
            return None;
        }
        let comb = |r: usize| JacobianColumn {
            dof: o + r,
            lin: c[0].lin * t[(0, r)] + c[1].lin * t[(1, r)] + c[2].lin * t[(2, r)],
            ang: c[0].ang * t[(0, r)] + c[1].ang * t[(1, r)] + c[2].ang * t[(2, r)],
        };
        Some((o, [comb(0), comb(1), comb(2)]))
    }

    /// `Φ_q`, with `dv`: `Φ_q T(dv)` (see `Dae::constraint_jacobian_on_increment`).
    fn constraint_jacobian_with(&self, t: f64, q: &[f64], dv: Option<&[f64]>, stamp: &mut Stamp) {
        let mut rot: [Option<(usize, [JacobianColumn; 3])>; MAX_MARKERS] = [None; MAX_MARKERS];
        let kc = self.kinematics(q, Some(t));
        for (s, ev) in self.constraints.iter().zip(&kc.evals) {
            let ms = s.c.markers();
            for (mi, m) in ms.iter().enumerate() {
                rot[mi] = self.rotated_columns(&*self.markers[m.0], kc.cols(*m), dv);
            }
            for e in 0..s.c.n_eq() {
                if !s.active[e] {
                    continue;
                }
                for (mi, m) in ms.iter().enumerate() {
                    let g = &ev.grad[e][mi];
                    for col in kc.cols(*m) {
                        let val = g.dp.dot(&col.lin) + g.dphi.dot(&col.ang);
                        match &rot[mi] {
                            // Φ_q T in the constraint rows; the mirrored
                            // Φ_qᵀ of the constraint forces keeps Φ_q.
                            Some((o, tc)) if col.dof >= *o && col.dof < o + 3 => {
                                let c = &tc[col.dof - o];
                                let tval = g.dp.dot(&c.lin) + g.dphi.dot(&c.ang);
                                stamp.add_with_transpose(s.rows[e], col.dof, tval, val);
                            }
                            _ => stamp.add(s.rows[e], col.dof, val),
                        }
                    }
                }
            }
        }
    }

    /// The tangent matrix; with `dv`, the configuration columns composed
    /// with the tangent operator `T(dv)` (see `Dae::tangent_matrix_on_increment`).
    fn tangent_matrix_with(
        &self,
        x: &DaePoint<'_>,
        dv: Option<&[f64]>,
        f: MatrixFactors,
        stamp: &mut Stamp,
    ) {
        let (t, q, v, lambda) = (x.t, x.q, x.v, x.lambda);
        // Bodies: f.mass · diag(m I, J) + f.damping · gyroscopic.
        for s in &self.slots {
            let i = match s.kind {
                SlotKind::Rigid(i) => i,
                SlotKind::Flex(i) => {
                    self.flex_tangent(i, s, x, dv, f, stamp);
                    continue;
                }
            };
            let b = &self.bodies[i];
            let o = s.v_off;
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
        // With a rotation increment, the stiffness part separately (its
        // columns take the tangent operator, the damping part's do not).
        let mut kstiff = [0.0; 36 * MAX_FORCE_MARKERS * MAX_FORCE_MARKERS];
        let mut rot: [Option<(usize, [JacobianColumn; 3])>; MAX_FORCE_MARKERS] =
            [None; MAX_FORCE_MARKERS];
        let recording = stamp.is_recording();
        let kin = self.kinematics(q, None);
        for fe in &self.forces {
            let ms = fe.markers();
            let m = ms.len();
            let n = 6 * m;
            let mut split = false;
            if !recording {
                for (k, mk) in ms.iter().enumerate() {
                    states[k] = kin.state(*mk, v);
                    rot[k] = if f.stiffness != 0.0 {
                        self.rotated_columns(&*self.markers[mk.0], kin.cols(*mk), dv)
                    } else {
                        None
                    };
                    split |= rot[k].is_some();
                }
                if split {
                    fe.jacobian(t, &states[..m], 0.0, f.damping, &mut kmat[..n * n]);
                    fe.jacobian(t, &states[..m], f.stiffness, 0.0, &mut kstiff[..n * n]);
                } else {
                    fe.jacobian(t, &states[..m], f.stiffness, f.damping, &mut kmat[..n * n]);
                }
            }
            let entry =
                |ca: &JacobianColumn, cb: &JacobianColumn, a: usize, b: usize, k: &[f64]| {
                    let mut val = 0.0;
                    for rr in 0..6 {
                        let ja = if rr < 3 { ca.lin[rr] } else { ca.ang[rr - 3] };
                        if ja == 0.0 {
                            continue;
                        }
                        for cc in 0..6 {
                            let jb = if cc < 3 { cb.lin[cc] } else { cb.ang[cc - 3] };
                            val += ja * k[(6 * a + rr) * n + 6 * b + cc] * jb;
                        }
                    }
                    val
                };
            for (a, ma) in ms.iter().enumerate() {
                for ca in kin.cols(*ma) {
                    for (b, mb) in ms.iter().enumerate() {
                        for &cb in kin.cols(*mb) {
                            let mut val = 0.0;
                            if !recording {
                                val = entry(ca, &cb, a, b, &kmat);
                                if split {
                                    let cbt = match &rot[b] {
                                        Some((o, tc)) if cb.dof >= *o && cb.dof < o + 3 => {
                                            tc[cb.dof - o]
                                        }
                                        _ => cb,
                                    };
                                    val += entry(ca, &cbt, a, b, &kstiff);
                                }
                            }
                            stamp.add(ca.dof, cb.dof, val);
                        }
                    }
                }
            }
        }
        drop(kin);
        // Constraints: geometric stiffness ∂(Φ_qᵀ λ)/∂q by central
        // differences over the bodies each constraint touches.
        let mut guard = self.scratch.borrow_mut();
        let sc = &mut *guard;
        if sc.q.len() != q.len() {
            sc.q.resize(q.len(), 0.0);
        }
        sc.q.copy_from_slice(q);
        for cs in &self.constraints {
            let (ub, nb) = self.unique_bodies(cs.c.markers());
            // Local numbering: the touched bodies' velocity coordinates in order.
            let mut base = [0usize; MAX_MARKERS + 1];
            for jb in 0..nb {
                base[jb + 1] = base[jb] + self.slots[ub[jb]].n_v;
            }
            let nl = base[nb];
            if sc.kloc.len() < nl * nl {
                sc.kloc.resize(nl * nl, 0.0);
                sc.gp.resize(nl, 0.0);
                sc.gm.resize(nl, 0.0);
            }
            sc.kloc[..nl * nl].iter_mut().for_each(|x| *x = 0.0);
            let do_fd = !recording && f.stiffness != 0.0 && cs.active.iter().any(|&a| a);
            if do_fd {
                for jb in 0..nb {
                    let sl = self.slots[ub[jb]];
                    for c in 0..sl.n_v {
                        let h = if c < 3 {
                            1e-7 * (1.0
                                + q[sl.q_off..sl.q_off + 3]
                                    .iter()
                                    .fold(0.0f64, |m, x| m.max(x.abs())))
                        } else if c < 6 {
                            1e-7
                        } else {
                            1e-7 * (1.0 + q[sl.q_off + 1 + c].abs())
                        };
                        for sign in [1.0, -1.0] {
                            let g = if sign > 0.0 { &mut sc.gp } else { &mut sc.gm };
                            g[..nl].iter_mut().for_each(|x| *x = 0.0);
                            Self::perturb_slot(&mut sc.q, &sl, c, sign * h);
                            self.constraint_force(cs, t, &sc.q, lambda, &mut |dof, val| {
                                for kb in 0..nb {
                                    let o = &self.slots[ub[kb]];
                                    if dof >= o.v_off && dof < o.v_off + o.n_v {
                                        g[base[kb] + dof - o.v_off] += val;
                                    }
                                }
                            });
                            sc.q[sl.q_off..sl.q_off + sl.n_q]
                                .copy_from_slice(&q[sl.q_off..sl.q_off + sl.n_q]);
                        }
                        for rr in 0..nl {
                            sc.kloc[rr * nl + base[jb] + c] = (sc.gp[rr] - sc.gm[rr]) / (2.0 * h);
                        }
                    }
                    if let Some(tm) = Self::slot_tangent(&sl, dv) {
                        let c0 = base[jb] + 3;
                        for rr in 0..nl {
                            let row = &mut sc.kloc[rr * nl + c0..rr * nl + c0 + 3];
                            let k = [row[0], row[1], row[2]];
                            for (c, out) in row.iter_mut().enumerate() {
                                *out = k[0] * tm[(0, c)] + k[1] * tm[(1, c)] + k[2] * tm[(2, c)];
                            }
                        }
                    }
                }
            }
            for ja in 0..nb {
                let sa = self.slots[ub[ja]];
                for jc in 0..nb {
                    let sb = self.slots[ub[jc]];
                    for rr in 0..sa.n_v {
                        for cc in 0..sb.n_v {
                            stamp.add(
                                sa.v_off + rr,
                                sb.v_off + cc,
                                f.stiffness * sc.kloc[(base[ja] + rr) * nl + base[jc] + cc],
                            );
                        }
                    }
                }
            }
        }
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
            n_q: self.n_q,
            n_v: self.n_v,
            n_c: self.n_c,
        }
    }

    fn retract_into(&self, q: &[f64], dv: &[f64], q_out: &mut [f64]) {
        q_out.copy_from_slice(q);
        for s in &self.slots {
            Self::retract_frame(q_out, s.q_off, &dv[s.v_off..s.v_off + 6]);
            for k in 6..s.n_v {
                q_out[s.q_off + 1 + k] += dv[s.v_off + k];
            }
        }
    }

    fn residual_into(&self, x: &DaePoint<'_>, r: &mut [f64]) {
        let (t, q, v, vdot, lambda) = (x.t, x.q, x.v, x.vdot, x.lambda);
        {
            let mut sc = self.flex_scratch.borrow_mut();
            for s in &self.slots {
                let o = s.v_off;
                match s.kind {
                    SlotKind::Rigid(i) => {
                        let b = &self.bodies[i];
                        let (a, wd) = body_v(vdot, o);
                        let (_, w) = body_v(v, o);
                        let fl = a * b.mass - self.gravity * b.mass;
                        let jw = b.inertia * w;
                        let fr = b.inertia * wd + w.cross(&jw);
                        r[o..o + 3].copy_from_slice(fl.as_slice());
                        r[o + 3..o + 6].copy_from_slice(fr.as_slice());
                    }
                    SlotKind::Flex(i) => {
                        let out = &mut r[o..o + s.n_v];
                        self.flex_residual_nl(i, s, q, v, vdot, &mut sc.work, out);
                        let fb = &self.flex[i];
                        for k in 0..fb.n {
                            out[6 + k] += fb.k[k] * q[s.q_off + 7 + k] + fb.d[k] * v[o + 6 + k];
                        }
                    }
                }
            }
        }
        let mut states = [MarkerState {
            pose: Pose::identity(),
            vel: V3::zeros(),
            omega: V3::zeros(),
        }; MAX_FORCE_MARKERS];
        let mut w = [Wrench::default(); MAX_FORCE_MARKERS];
        let kc = self.kinematics(q, Some(t));
        for f in &self.forces {
            let ms = f.markers();
            for (k, m) in ms.iter().enumerate() {
                states[k] = kc.state(*m, v);
            }
            f.wrenches(t, &states[..ms.len()], &mut w[..ms.len()]);
            for (k, m) in ms.iter().enumerate() {
                for col in kc.cols(*m) {
                    r[col.dof] -= col.lin.dot(&w[k].force) + col.ang.dot(&w[k].torque);
                }
            }
        }
        for (s, ev) in self.constraints.iter().zip(&kc.evals) {
            self.constraint_force_cached(s, ev, &kc, lambda, &mut |dof, val| r[dof] += val);
        }
    }

    fn constraints_into(&self, t: f64, q: &[f64], phi: &mut [f64]) {
        let kc = self.kinematics(q, Some(t));
        for (s, ev) in self.constraints.iter().zip(&kc.evals) {
            for e in 0..s.c.n_eq() {
                if s.active[e] {
                    phi[s.rows[e]] = ev.phi[e];
                }
            }
        }
    }

    fn constraint_rate_into(&self, t: f64, q: &[f64], phi_t: &mut [f64]) {
        let kc = self.kinematics(q, Some(t));
        for (s, ev) in self.constraints.iter().zip(&kc.evals) {
            for e in 0..s.c.n_eq() {
                if s.active[e] {
                    phi_t[s.rows[e]] = ev.phi_t[e];
                }
            }
        }
    }

    fn tangent_matrix(&self, x: &DaePoint<'_>, f: MatrixFactors, stamp: &mut Stamp) {
        self.tangent_matrix_with(x, None, f, stamp);
    }

    fn constraint_jacobian(&self, t: f64, q: &[f64], stamp: &mut Stamp) {
        self.constraint_jacobian_with(t, q, None, stamp);
    }

    fn constraint_jacobian_on_increment(&self, t: f64, q: &[f64], dv: &[f64], stamp: &mut Stamp) {
        self.constraint_jacobian_with(t, q, Some(dv), stamp);
    }

    fn tangent_matrix_on_increment(
        &self,
        x: &DaePoint<'_>,
        dv: &[f64],
        f: MatrixFactors,
        stamp: &mut Stamp,
    ) {
        self.tangent_matrix_with(x, Some(dv), f, stamp);
    }

    fn coordinate_name(&self, dof: usize) -> String {
        const FRAME: [&str; 6] = ["x", "y", "z", "ω_x (body)", "ω_y (body)", "ω_z (body)"];
        for s in &self.slots {
            if dof >= s.v_off && dof < s.v_off + s.n_v {
                let k = dof - s.v_off;
                let (kind, name) = match s.kind {
                    SlotKind::Rigid(i) => ("body", &self.bodies[i].name),
                    SlotKind::Flex(i) => ("flexible body", &self.flex[i].name),
                };
                return if k < 6 {
                    format!("{kind} {name}, {}", FRAME[k])
                } else {
                    format!("{kind} {name}, mode {}", k - 6)
                };
            }
        }
        format!("velocity coordinate {dof}")
    }

    fn equation_name_of_row(&self, row: usize) -> String {
        match self.row_owners().get(row) {
            Some(&(c, e)) => {
                let (name, label) = self.equation_name(c, e);
                format!("constraint {name}, {label}")
            }
            None => format!("constraint equation {row}"),
        }
    }

    fn step_accepted(&mut self, _t: f64, q: &[f64], _v: &[f64]) -> Result<()> {
        // Constraint state (unwrapped angles) may change: the cached
        // equations no longer hold.
        self.kin.get_mut().evals_valid = false;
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
