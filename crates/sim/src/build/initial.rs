//! The initial state of a load case: the assembled reference
//! configuration with the case's joint speeds as steady motion, or the
//! static equilibrium found by continuation with anchoring springs.

use clonk_mbd::{Dae, DaePoint, System};
use clonk_model::model::InitialState;
use clonk_model::spec::JointKind as FileJointKind;

use super::{mbd, unsupported, BuildError, InitialValues, Simulation};

impl Simulation {
    /// The initial state of the load case: the assembled reference
    /// configuration with the case's joint speeds, or the static
    /// equilibrium under the loads at t = 0 (motionless).
    pub fn initial_state(&self) -> Result<InitialValues, BuildError> {
        let sys = &self.system;
        let (mut q, mut v) = sys.initial_state();
        let nc = clonk_mbd::Dae::sizes(sys).n_c;
        let mut lambda = vec![0.0; nc];
        let item = format!("load case `{}`", self.case);
        mbd(
            &item,
            clonk_mbd::assembly::assemble_positions(sys, 0.0, &mut q, 1e-12, 50),
        )?;
        match self.initial_kind {
            InitialState::Static => {
                v.iter_mut().for_each(|x| *x = 0.0);
                // Continuation: first with springs ε (q − q₀) on every body,
                // ε = 10⁻¹, 10⁻², 10⁻³ of the largest tangent stiffness, each
                // anchored at the previous stage's solution, so that parts
                // held only through a gear lash (zero stiffness in the dead
                // zone) move onto the flank in bounded steps; then without.
                let kmax = self.stiffness_scale(&q);
                let what = format!("{item}: static equilibrium");
                // Tolerances scaled to the model (clonk_mbd::assembly::
                // static_equilibrium_scaled): 1e-10 of the largest applied
                // generalized force — the residual at the unloaded
                // reference configuration, loads and gravity — above the
                // rounding floor 16 ε (‖K‖ ‖q‖ + F). A fixed 1e-9 N sat at
                // that floor on the seed-000 rig and converged or not with
                // the load.
                let force_scale = self.applied_force_scale(&q);
                let opts = clonk_mbd::assembly::StaticOptions {
                    rtol: 1e-10,
                    force_scale,
                    max_iter: 100,
                    absolute: None,
                };
                for eps in [1e-1, 1e-2, 1e-3] {
                    let soft = Anchored {
                        sys,
                        frames: self
                            .parts
                            .iter()
                            .flatten()
                            .map(|b| self.offsets(*b))
                            .collect(),
                        q0: q.clone(),
                        eps: eps * kmax,
                    };
                    mbd(
                        &format!("{what} (continuation stage with anchoring springs {eps:e} of the largest stiffness)"),
                        clonk_mbd::assembly::static_equilibrium_scaled(
                            &soft,
                            0.0,
                            &mut q,
                            &mut lambda,
                            &opts,
                        ),
                    )?;
                }
                mbd(
                    &what,
                    clonk_mbd::assembly::static_equilibrium_scaled(
                        sys,
                        0.0,
                        &mut q,
                        &mut lambda,
                        &opts,
                    ),
                )?;
            }
            InitialState::Assembled | InitialState::Given => {
                if self.speeds.is_empty() {
                    mbd(
                        &item,
                        clonk_mbd::assembly::project_velocities(sys, 0.0, &q, &mut v),
                    )?;
                } else {
                    v = self.steady_velocities(&item, &q)?;
                }
            }
        }
        Ok(InitialValues { q, v, lambda })
    }
}
impl Simulation {
    /// Velocities of steady motion at the prescribed joint speeds: the
    /// joint speeds and a zero rate of every gear mesh are rows that `v`
    /// must meet, the joints hold exactly, and every elastic force element
    /// the rows leave free takes zero deformation rate
    /// (`clonk_mbd::assembly::steady_velocities`). Gear meshes and bushings
    /// are force elements, not constraints, so a plain velocity projection
    /// would leave every shaft behind a gear pair or a bolted flange at
    /// rest. A row that cannot be met (a wheel without a free bearing, two
    /// speeds on one shaft) is an error naming it.
    fn steady_velocities(&self, item: &str, q: &[f64]) -> Result<Vec<f64>, BuildError> {
        let sys = &self.system;
        let nv = sys.sizes().n_v;
        let mut rows: Vec<f64> = Vec::new();
        let mut rhs: Vec<f64> = Vec::new();
        let mut names: Vec<String> = Vec::new();
        let mut scale = 0.0f64;
        let mut e = vec![0.0; nv];
        for &(j, w) in &self.speeds {
            let h = &self.joints[j];
            for k in 0..nv {
                e[k] = 1.0;
                let rate = if h.kind == FileJointKind::Translational {
                    let si = sys.marker_state(h.marker_i, q, &e);
                    let sj = sys.marker_state(h.marker_j, q, &e);
                    (si.vel - sj.vel).dot(&sj.pose.axis(2))
                } else {
                    self.joint_rate(j, q, &e)
                };
                rows.push(rate);
                e[k] = 0.0;
            }
            rhs.push(w);
            names.push(format!("joint `{}` speed {w:.6e}", h.name));
            scale = scale.max(w.abs());
        }
        let zero = vec![0.0; nv];
        for (gi, g) in self.gears.iter().enumerate() {
            let x0 = self.gear_output(gi, q, &zero).x_rate;
            for k in 0..nv {
                e[k] = 1.0;
                rows.push(self.gear_output(gi, q, &e).x_rate - x0);
                e[k] = 0.0;
            }
            rhs.push(-x0);
            names.push(format!("gear pair `{}` mesh rate 0", g.name));
        }
        let (v, res) = mbd(
            item,
            clonk_mbd::assembly::steady_velocities(sys, 0.0, q, &rows, &rhs),
        )?;
        // Rows are rates in rad/s (joints) or m/s (meshes, pitch radii of
        // centimetres): 1e-9 of the largest prescribed speed, as rad/s or
        // as m/s at a 1 m radius, is far below either.
        let tol = 1e-9 * scale.max(1e-3);
        let bad: Vec<String> = res
            .iter()
            .zip(&names)
            .filter(|(r, _)| r.abs() > tol)
            .map(|(r, n)| format!("{n} missed by {r:.3e}"))
            .collect();
        if !bad.is_empty() {
            return Err(unsupported(
                item.to_string(),
                format!(
                    "the initial speeds cannot all be met together ({}); a wheel without a free bearing, or two speeds on one shaft?",
                    bad.join(", ")
                ),
            ));
        }
        Ok(v)
    }

    /// The largest applied generalized force at `q` (the reference
    /// configuration: springs unloaded), `‖g(q, 0, 0)‖∞` with λ = 0 — loads,
    /// gravity, preloads [N, N m]; at least 1e-3 so that an unloaded model
    /// still has a scale.
    fn applied_force_scale(&self, q: &[f64]) -> f64 {
        let n = self.system.sizes();
        let (zv, zc) = (vec![0.0; n.n_v], vec![0.0; n.n_c]);
        let mut r = vec![0.0; n.n_v];
        let x = DaePoint {
            t: 0.0,
            q,
            v: &zv,
            vdot: &zv,
            lambda: &zc,
        };
        self.system.residual_into(&x, &mut r);
        r.iter()
            .filter(|x| x.is_finite())
            .fold(0.0f64, |m, x| m.max(x.abs()))
            .max(1e-3)
    }

    /// Largest diagonal entry of the tangent stiffness at `q` (a scale for
    /// the continuation spring of the static solve).
    fn stiffness_scale(&self, q: &[f64]) -> f64 {
        let n = self.system.sizes();
        let (zv, zc) = (vec![0.0; n.n_v], vec![0.0; n.n_c]);
        let (mut rp, mut rm) = (vec![0.0; n.n_v], vec![0.0; n.n_v]);
        let (mut qp, mut dv) = (q.to_vec(), vec![0.0; n.n_v]);
        let mut kmax = 0.0f64;
        for j in 0..n.n_v {
            for (sign, out) in [(1.0, &mut rp), (-1.0, &mut rm)] {
                dv[j] = sign * 1e-6;
                self.system.retract_into(q, &dv, &mut qp);
                let x = DaePoint {
                    t: 0.0,
                    q: &qp,
                    v: &zv,
                    vdot: &zv,
                    lambda: &zc,
                };
                self.system.residual_into(&x, out);
            }
            dv[j] = 0.0;
            kmax = kmax.max(((rp[j] - rm[j]) / 2e-6).abs());
        }
        kmax.max(1.0)
    }
}

/// The system with a spring `ε (q − q₀)` on every body coordinate
/// (positions in world, rotations as `log(R₀ᵀ R)` in body axes).
struct Anchored<'a> {
    sys: &'a System,
    /// `(q offset, v offset)` of every body frame, rigid and flexible.
    frames: Vec<(usize, usize)>,
    q0: Vec<f64>,
    eps: f64,
}

impl Dae for Anchored<'_> {
    fn sizes(&self) -> clonk_mbd::DaeSizes {
        self.sys.sizes()
    }
    fn retract_into(&self, q: &[f64], dv: &[f64], q_out: &mut [f64]) {
        self.sys.retract_into(q, dv, q_out)
    }
    fn residual_into(&self, x: &DaePoint<'_>, r: &mut [f64]) {
        self.sys.residual_into(x, r);
        for &(o, ov) in &self.frames {
            for k in 0..3 {
                r[ov + k] += self.eps * (x.q[o + k] - self.q0[o + k]);
            }
            let r0 = clonk_mbd::marker::body_rotation(&self.q0, o);
            let r1 = clonk_mbd::marker::body_rotation(x.q, o);
            // log(R₀ᵀ R) through the quaternion (Shepperd): the angle of
            // `Rotation3::scaled_axis` is acos((tr − 1)/2), NaN when rounding
            // puts the trace of a near-identity product above 3 (it did, in
            // a stage started next to its anchor).
            let rel = nalgebra::Rotation3::from_matrix_unchecked(r0.transpose() * r1);
            let th = nalgebra::UnitQuaternion::from_rotation_matrix(&rel).scaled_axis();
            for k in 0..3 {
                r[ov + 3 + k] += self.eps * th[k];
            }
        }
    }
    fn constraints_into(&self, t: f64, q: &[f64], phi: &mut [f64]) {
        self.sys.constraints_into(t, q, phi)
    }
    fn coordinate_name(&self, dof: usize) -> String {
        self.sys.coordinate_name(dof)
    }
    fn equation_name_of_row(&self, row: usize) -> String {
        self.sys.equation_name_of_row(row)
    }
    fn constraint_rate_into(&self, t: f64, q: &[f64], phi_t: &mut [f64]) {
        self.sys.constraint_rate_into(t, q, phi_t)
    }
    fn tangent_matrix(
        &self,
        x: &DaePoint<'_>,
        f: clonk_mbd::MatrixFactors,
        stamp: &mut clonk_mbd::Stamp,
    ) {
        self.sys.tangent_matrix(x, f, stamp)
    }
    fn constraint_jacobian(&self, t: f64, q: &[f64], stamp: &mut clonk_mbd::Stamp) {
        self.sys.constraint_jacobian(t, q, stamp)
    }
}
