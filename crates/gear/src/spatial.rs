//! The mesh force as a 3-D force and moment on each gear body, for a 3-D
//! solver, and the bearing reactions that hold each gear centre.

/// A 3-vector in whatever frame the caller uses (world or mesh-local).
pub type Vec3 = [f64; 3];

#[inline]
fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline]
fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
fn axpy(s: f64, a: Vec3, b: Vec3) -> Vec3 {
    [s * a[0] + b[0], s * a[1] + b[1], s * a[2] + b[2]]
}

#[inline]
fn unit(a: Vec3) -> Vec3 {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// Hand of the pinion's helix (the wheel has the other hand).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum HelixHand {
    /// Right hand: the helix advances along +axis while turning positively
    /// about it, like a right-hand screw thread.
    #[default]
    Right,
    /// Left hand.
    Left,
}

impl HelixHand {
    fn sign(self) -> f64 {
        match self {
            HelixHand::Right => 1.0,
            HelixHand::Left => -1.0,
        }
    }
}

/// Where and along what the line-of-action force F acts on one flank:
/// the force on the wheel is F · `direction` applied at `point`, the force
/// on the pinion its opposite. `direction` is scaled so that its transverse
/// part has unit length: F is the transverse line-of-action force (the
/// scalar of the torsional model), the helical axial part rides along.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlankAction {
    /// Point of application (m).
    pub point: Vec3,
    /// Force on the wheel per unit F.
    pub direction: Vec3,
}

/// Line-of-action geometry of a gear pair in one frame.
///
/// Sign convention shared with the torsional kernel: the pinion angle φ1 is
/// positive about `axis[0]`, the wheel angle φ2 positive about `axis[1]`,
/// and in mesh both advance positively (for an external parallel pair
/// `axis[1] = −axis[0]`). F > 0 loads the drive flank, F < 0 the coast
/// flank; the moments about the axes are −R1 F and +R2 F.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialMesh {
    /// Gear centres c1, c2 (m): the points whose bearings react the force.
    pub centre: [Vec3; 2],
    /// Positive rotation axes (unit) of pinion and wheel.
    pub axis: [Vec3; 2],
    /// Drive flank (F > 0).
    pub drive: FlankAction,
    /// Coast flank (F < 0).
    pub coast: FlankAction,
}

/// Force and moment on each gear body, and the bearing reactions.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeshWrench {
    /// Tooth force on pinion and wheel (N).
    pub force: [Vec3; 2],
    /// Tooth moment on pinion and wheel about their centres (N·m).
    pub moment: [Vec3; 2],
    /// Bearing reaction force on each gear, −force (N).
    pub bearing_force: [Vec3; 2],
    /// Bearing reaction moment on each gear: minus the tooth moment's part
    /// normal to the gear axis (the tilting moment of the radial and axial
    /// tooth forces; the axial part is the shaft torque) (N·m).
    pub bearing_moment: [Vec3; 2],
}

impl SpatialMesh {
    /// An external parallel-axis helical (or spur) pair.
    ///
    /// `pinion_centre`, `axis` (pinion positive rotation axis) and
    /// `toward_wheel` (any vector with a component normal to `axis`
    /// pointing from the pinion to the wheel centre) place it; the radii
    /// are the working pitch radii r_w1, r_w2 (m), `alpha_wt` the working
    /// transverse pressure angle and `beta_b` the base helix angle (rad).
    /// Both flanks act at the pitch point at mid-face; transverse unit
    /// direction cos α_wt t ± sin α_wt e_c (t = axis × e_c), axial part
    /// −hand · tan β_b · axis (a right-hand pinion driving positively is
    /// pushed along +axis, like a screw driven into a nut).
    #[allow(clippy::too_many_arguments)]
    pub fn parallel_helical(
        pinion_centre: Vec3,
        axis: Vec3,
        toward_wheel: Vec3,
        working_radius: [f64; 2],
        alpha_wt: f64,
        beta_b: f64,
        hand: HelixHand,
    ) -> Self {
        let a = unit(axis);
        let e_c = unit(axpy(-dot(toward_wheel, a), a, toward_wheel));
        let t = cross(a, e_c);
        let (s, c) = alpha_wt.sin_cos();
        let ax = -hand.sign() * beta_b.tan();
        let pitch_point = axpy(working_radius[0], e_c, pinion_centre);
        let wheel_centre = axpy(working_radius[0] + working_radius[1], e_c, pinion_centre);
        let dir = |radial: f64| {
            [
                c * t[0] + radial * e_c[0] + ax * a[0],
                c * t[1] + radial * e_c[1] + ax * a[1],
                c * t[2] + radial * e_c[2] + ax * a[2],
            ]
        };
        Self {
            centre: [pinion_centre, wheel_centre],
            axis: [a, [-a[0], -a[1], -a[2]]],
            drive: FlankAction {
                point: pitch_point,
                direction: dir(s),
            },
            coast: FlankAction {
                point: pitch_point,
                direction: dir(-s),
            },
        }
    }

    /// A pair that pushes purely tangentially at the given contact radii
    /// R1, R2 (m): centres on the local x axis, contact at (R1, 0, 0),
    /// pinion axis +z, wheel axis −z. This is the planar reading of seed
    /// 000's lash mesh x = r3 θ3 − r4 θ4; give a bevel or hypoid pair its
    /// real geometry with [`SpatialMesh::parallel_helical`]-like data
    /// through the public fields instead.
    pub fn tangential(radius: [f64; 2]) -> Self {
        let point = [radius[0], 0.0, 0.0];
        let flank = FlankAction {
            point,
            direction: [0.0, 1.0, 0.0],
        };
        Self {
            centre: [[0.0; 3], [radius[0] + radius[1], 0.0, 0.0]],
            axis: [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]],
            drive: flank,
            coast: flank,
        }
    }

    /// Writes the force and moments of a line-of-action force F (N,
    /// positive on the drive flank) into `out`.
    #[inline]
    pub fn wrench_into(&self, force: f64, out: &mut MeshWrench) {
        let flank = if force >= 0.0 {
            &self.drive
        } else {
            &self.coast
        };
        let f2 = [
            force * flank.direction[0],
            force * flank.direction[1],
            force * flank.direction[2],
        ];
        let f1 = [-f2[0], -f2[1], -f2[2]];
        let f = [f1, f2];
        for (i, fi) in f.iter().enumerate() {
            let fi = *fi;
            let m = cross(sub(flank.point, self.centre[i]), fi);
            let along = dot(m, self.axis[i]);
            let tilt = axpy(-along, self.axis[i], m);
            out.force[i] = fi;
            out.moment[i] = m;
            out.bearing_force[i] = [-fi[0], -fi[1], -fi[2]];
            out.bearing_moment[i] = [-tilt[0], -tilt[1], -tilt[2]];
        }
    }
}
