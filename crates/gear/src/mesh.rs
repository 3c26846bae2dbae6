//! The evaluation kernel of one gear mesh for a multibody solver.

use crate::contact::{dead_zone, hunt_crossley_factor, ContactLaw, ContactMemory, ContactState};
use crate::contact_lines::{StiffnessCurve, StiffnessVariation};
use crate::error::{require, GearError};
use crate::iso6336::MeshStiffness;
use crate::spatial::{HelixHand, MeshWrench, ParallelHelicalPair, SpatialMesh};
use clonk_mbd::rotation::V3;

/// Mesh stiffness along the line of action.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MeshStiffnessModel {
    /// k(θ1) from the contact lines (or their mean).
    Curve(StiffnessCurve),
    /// A constant k (N/m), e.g. a bevel/hypoid final drive (seed 000 eq. 4).
    Constant(f64),
}

impl MeshStiffnessModel {
    /// k (N/m) and dk/dφ1 (N/m/rad) at pinion angle φ1.
    #[inline]
    pub fn stiffness(&self, phi1: f64) -> (f64, f64) {
        match self {
            MeshStiffnessModel::Curve(c) => c.stiffness(phi1),
            MeshStiffnessModel::Constant(k) => (*k, 0.0),
        }
    }
}

/// State of the two shafts that the kernel reads: pinion and wheel angles
/// φ1, φ2 (rad) and speeds ω1, ω2 (rad/s), each positive in its own
/// running sense (see [`SpatialMesh`]). The mesh is autonomous: k follows
/// the pinion roll angle (seed 001 eq. 12), not time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeshInput {
    pub phi: [f64; 2],
    pub omega: [f64; 2],
}

/// Everything one evaluation writes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeshOutput {
    /// Line-of-action force F (N); > 0 on the drive flank.
    pub force: f64,
    /// Torques on pinion and wheel shafts about their positive axes,
    /// T1 = −R1 F, T2 = R2 F (N·m).
    pub torque: [f64; 2],
    /// ∂T_i/∂φ_j (N·m/rad), row i, column j.
    pub dtorque_dphi: [[f64; 2]; 2],
    /// ∂T_i/∂ω_j (N·m·s/rad).
    pub dtorque_domega: [[f64; 2]; 2],
    /// Relative displacement x = R1 φ1 − R2 φ2 (m).
    pub x: f64,
    /// Its rate ẋ (m/s).
    pub x_rate: f64,
    /// Penetration p = |h(x)| beyond the backlash (m).
    pub penetration: f64,
    /// Its rate ṗ (m/s), > 0 while closing.
    pub penetration_rate: f64,
    /// Event function |x| − b (m): crosses zero at a lash edge.
    pub lash_margin: f64,
    /// Stiffness used, k(φ1) (N/m).
    pub stiffness: f64,
    /// Which flank carries load.
    pub state: ContactState,
    /// Forces and moments on both gears and their bearings, in the mesh's
    /// spatial frame.
    pub wrench: MeshWrench,
}

/// The scalar contact force on the line of action and its partial
/// derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LineForce {
    /// F (N), > 0 on the drive flank.
    pub force: f64,
    /// ∂F/∂x (N/m).
    pub dforce_dx: f64,
    /// ∂F/∂ẋ (N·s/m).
    pub dforce_dx_rate: f64,
    /// ∂F/∂θ1 through k(θ1) (N/rad).
    pub dforce_dphi1: f64,
    /// Penetration p (m).
    pub penetration: f64,
    /// ṗ (m/s).
    pub penetration_rate: f64,
    /// k(θ1) (N/m).
    pub stiffness: f64,
    /// Which flank carries load.
    pub state: ContactState,
}

/// How [`GearMesh::from_iso`] turns an ISO stiffness into a mesh law.
/// `Default`: contact-line stiffness, phase 0, right-hand pinion, the
/// default contact law.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IsoMeshOptions {
    /// Contact-line stiffness k(θ1) or its mean.
    pub variation: StiffnessVariation,
    /// Mesh phase u0 at φ1 = 0 (mesh periods).
    pub roll_phase: f64,
    /// Hand of the pinion's helix (sets the sign of the axial force).
    pub hand: HelixHand,
    /// Contact law.
    pub law: ContactLaw,
}

/// One gear mesh: radii, backlash, stiffness, contact law, and the spatial
/// line-of-action geometry for bearing forces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GearMesh {
    /// Lever arms R1, R2 of the line-of-action force (m); base radii for an
    /// involute pair.
    pub radius: [f64; 2],
    /// Half the total backlash on the line of action, b (m).
    pub half_backlash: f64,
    /// Stiffness model.
    pub stiffness: MeshStiffnessModel,
    /// Contact law.
    pub law: ContactLaw,
    /// Calibrated Hunt–Crossley factor χ of `law.restitution`
    /// ([`hunt_crossley_factor`]).
    pub hunt_crossley_factor: f64,
    /// Spatial geometry (bearing forces, 3-D wrench).
    pub spatial: SpatialMesh,
}

impl GearMesh {
    /// A cylindrical involute pair from its ISO stiffness: R = base radii,
    /// backlash 2b = j_bn / cos β_b on the transverse line of action,
    /// k(θ1) = c_γα b L/L̄ (or its mean). The spatial frame is mesh-local:
    /// pinion centre at the origin, wheel centre on +x, pinion axis +z.
    pub fn from_iso(iso: &MeshStiffness, opts: &IsoMeshOptions) -> Result<Self, GearError> {
        let curve = iso.curve(opts.variation, opts.roll_phase);
        let spatial = SpatialMesh::parallel_helical(&ParallelHelicalPair {
            pinion_centre: V3::zeros(),
            axis: V3::z(),
            toward_wheel: V3::x(),
            working_radius: [0.5 * iso.working_diameter[0], 0.5 * iso.working_diameter[1]],
            alpha_wt: iso.alpha_wt,
            beta_b: iso.beta_b,
            hand: opts.hand,
        });
        Self::new(
            iso.base_radius(),
            iso.backlash_transverse,
            MeshStiffnessModel::Curve(curve),
            opts.law,
            spatial,
        )
    }

    /// A constant-stiffness lash mesh given by contact radii (seed 000
    /// eq. 4-5: k = k34 outside the lash δ34, 0 inside; x = r3 θ3 − r4 θ4),
    /// e.g. a bevel or hypoid final drive. `lash` is the total backlash δ on
    /// x (m). Bearing forces follow [`SpatialMesh::tangential`] unless the
    /// caller replaces `spatial`.
    pub fn lash_by_radii(
        radius: [f64; 2],
        stiffness: f64,
        lash: f64,
        law: ContactLaw,
    ) -> Result<Self, GearError> {
        require(stiffness > 0.0, "stiffness", stiffness, "must be positive")?;
        Self::new(
            radius,
            0.5 * lash,
            MeshStiffnessModel::Constant(stiffness),
            law,
            SpatialMesh::tangential(radius),
        )
    }

    /// The general constructor.
    pub fn new(
        radius: [f64; 2],
        half_backlash: f64,
        stiffness: MeshStiffnessModel,
        law: ContactLaw,
        spatial: SpatialMesh,
    ) -> Result<Self, GearError> {
        require(radius[0] > 0.0, "radius[0]", radius[0], "must be positive")?;
        require(radius[1] > 0.0, "radius[1]", radius[1], "must be positive")?;
        require(
            half_backlash >= 0.0,
            "backlash",
            half_backlash,
            "must not be negative",
        )?;
        law.validate()?;
        let chi = hunt_crossley_factor(law.restitution)?;
        Ok(Self {
            radius,
            half_backlash,
            stiffness,
            law,
            hunt_crossley_factor: chi,
            spatial,
        })
    }

    /// Effective mass on the line of action of two free inertias J1, J2
    /// (kg·m²): 1 / (R1²/J1 + R2²/J2) (kg).
    pub fn effective_mass(&self, inertia: [f64; 2]) -> f64 {
        let [r1, r2] = self.radius;
        1.0 / (r1 * r1 / inertia[0] + r2 * r2 / inertia[1])
    }

    /// The base pitch p_b = 2π R1 / z1 (m) of a toothed mesh; `None` for a
    /// lash mesh given by radii, which has no tooth count.
    pub fn base_pitch(&self) -> Option<f64> {
        match &self.stiffness {
            MeshStiffnessModel::Curve(c) if c.pinion_teeth > 0 => {
                Some(std::f64::consts::TAU * self.radius[0] / f64::from(c.pinion_teeth))
            }
            _ => None,
        }
    }

    /// The line-of-action force alone, for a 3-D solver that computes the
    /// relative displacement x and its rate ẋ on the line of action from its
    /// own kinematics (m, m/s); `phi1` is the pinion roll angle that sets
    /// k(θ1) (rad). No allocation.
    #[inline]
    pub fn line_force(&self, x: f64, x_rate: f64, phi1: f64, memory: &ContactMemory) -> LineForce {
        let (delta, ddelta_dx) = dead_zone(x, self.half_backlash);
        let (k, dk_dphi1) = self.stiffness.stiffness(phi1);
        let sign = if delta > 0.0 {
            1.0
        } else if delta < 0.0 {
            -1.0
        } else {
            0.0
        };
        let p = sign * delta;
        let pd = sign * x_rate * ddelta_dx;

        let law = &self.law;
        let vi = memory.impact_speed.max(law.reference_impact_speed);
        let g = self.hunt_crossley_factor / vi;
        let r = p / law.damping_ramp;
        let (ramp, dramp_dp) = if r >= 1.0 {
            (1.0, 0.0)
        } else {
            (
                r * r * (3.0 - 2.0 * r),
                6.0 * r * (1.0 - r) / law.damping_ramp,
            )
        };
        let hc = 1.0 + g * pd;
        let fm = k * p * hc + law.mesh_damping * pd * ramp;

        let (force, state, df_dx, df_dxd, df_dk) = if sign != 0.0 && fm > 0.0 {
            // F = sign·fm with p = sign·δ, ṗ = sign·ẋ: the signs cancel in
            // the derivatives with respect to x and ẋ.
            let dfm_dp = k * hc + law.mesh_damping * pd * dramp_dp;
            let dfm_dpd = k * p * g + law.mesh_damping * ramp;
            let state = if sign > 0.0 {
                ContactState::Drive
            } else {
                ContactState::Coast
            };
            (sign * fm, state, dfm_dp, dfm_dpd, sign * p * hc)
        } else {
            (0.0, ContactState::Lash, 0.0, 0.0, 0.0)
        };
        LineForce {
            force,
            dforce_dx: df_dx,
            dforce_dx_rate: df_dxd,
            dforce_dphi1: df_dk * dk_dphi1,
            penetration: p,
            penetration_rate: pd,
            stiffness: k,
            state,
        }
    }

    /// Evaluates force, torques, their Jacobians, contact state and bearing
    /// wrench. No allocation; `out` is overwritten completely.
    #[inline]
    pub fn evaluate_into(&self, input: &MeshInput, memory: &ContactMemory, out: &mut MeshOutput) {
        let [r1, r2] = self.radius;
        let mut x = r1 * input.phi[0] - r2 * input.phi[1];
        if let Some(pitch) = self.base_pitch() {
            // The teeth repeat every base pitch: a turn of either shaft
            // moves x by z·p_b, so x is taken to the nearest tooth pair.
            // This keeps the mesh right when the solver's shaft angles wrap
            // at ±π, as they do on a spinning driveline.
            x -= pitch * (x / pitch).round();
        }
        let xd = r1 * input.omega[0] - r2 * input.omega[1];
        let lf = self.line_force(x, xd, input.phi[0], memory);
        let force = lf.force;
        let df_dphi = [lf.dforce_dx * r1 + lf.dforce_dphi1, -lf.dforce_dx * r2];
        let df_domega = [lf.dforce_dx_rate * r1, -lf.dforce_dx_rate * r2];
        out.force = force;
        out.torque = [-r1 * force, r2 * force];
        out.dtorque_dphi = [
            [-r1 * df_dphi[0], -r1 * df_dphi[1]],
            [r2 * df_dphi[0], r2 * df_dphi[1]],
        ];
        out.dtorque_domega = [
            [-r1 * df_domega[0], -r1 * df_domega[1]],
            [r2 * df_domega[0], r2 * df_domega[1]],
        ];
        out.x = x;
        out.x_rate = xd;
        out.penetration = lf.penetration;
        out.penetration_rate = lf.penetration_rate;
        out.lash_margin = x.abs() - self.half_backlash;
        out.stiffness = lf.stiffness;
        out.state = lf.state;
        self.spatial.wrench_into(force, &mut out.wrench);
    }
}
