//! The mesh force as a 3-D force and moment on each gear body, for a 3-D
//! solver, and the bearing reactions that hold each gear centre. Vectors
//! are nalgebra's (`clonk_mbd::rotation::V3`), in whatever frame the
//! caller places the pair (world or mesh-local).

use clonk_mbd::rotation::V3;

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
    pub point: V3,
    /// Force on the wheel per unit F.
    pub direction: V3,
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
    pub centre: [V3; 2],
    /// Positive rotation axes (unit) of pinion and wheel.
    pub axis: [V3; 2],
    /// Drive flank (F > 0).
    pub drive: FlankAction,
    /// Coast flank (F < 0).
    pub coast: FlankAction,
}

/// Force and moment on each gear body, and the bearing reactions.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeshWrench {
    /// Tooth force on pinion and wheel (N).
    pub force: [V3; 2],
    /// Tooth moment on pinion and wheel about their centres (N·m).
    pub moment: [V3; 2],
    /// Bearing reaction force on each gear, −force (N).
    pub bearing_force: [V3; 2],
    /// Bearing reaction moment on each gear: minus the tooth moment's part
    /// normal to the gear axis (the tilting moment of the radial and axial
    /// tooth forces; the axial part is the shaft torque) (N·m).
    pub bearing_moment: [V3; 2],
}

/// Where an external parallel-axis helical (or spur) pair sits and how
/// its teeth are cut: the input of [`SpatialMesh::parallel_helical`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParallelHelicalPair {
    /// Pinion centre c1 (m).
    pub pinion_centre: V3,
    /// Pinion positive rotation axis (any length).
    pub axis: V3,
    /// Any vector with a component normal to `axis` pointing from the
    /// pinion to the wheel centre.
    pub toward_wheel: V3,
    /// Working pitch radii r_w1, r_w2 (m).
    pub working_radius: [f64; 2],
    /// Working transverse pressure angle α_wt (rad).
    pub alpha_wt: f64,
    /// Base helix angle β_b (rad), 0 for spur gears.
    pub beta_b: f64,
    /// Hand of the pinion's helix.
    pub hand: HelixHand,
}

impl SpatialMesh {
    /// An external parallel-axis helical (or spur) pair.
    ///
    /// Both flanks act at the pitch point at mid-face (on the line of
    /// centres at `r_w1` from the pinion centre); transverse unit direction
    /// cos α_wt t ± sin α_wt e_c (t = axis × e_c), axial part
    /// −hand · tan β_b · axis (a right-hand pinion driving positively is
    /// pushed along +axis, like a screw driven into a nut).
    pub fn parallel_helical(pair: &ParallelHelicalPair) -> Self {
        let a = pair.axis.normalize();
        let e_c = (a * -pair.toward_wheel.dot(&a) + pair.toward_wheel).normalize();
        let t = a.cross(&e_c);
        let (s, c) = pair.alpha_wt.sin_cos();
        let ax = -pair.hand.sign() * pair.beta_b.tan();
        let [r1, r2] = pair.working_radius;
        let pitch_point = e_c * r1 + pair.pinion_centre;
        let wheel_centre = e_c * (r1 + r2) + pair.pinion_centre;
        let dir = |radial: f64| t * c + e_c * radial + a * ax;
        Self {
            centre: [pair.pinion_centre, wheel_centre],
            axis: [a, -a],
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
        let flank = FlankAction {
            point: V3::new(radius[0], 0.0, 0.0),
            direction: V3::y(),
        };
        Self {
            centre: [V3::zeros(), V3::new(radius[0] + radius[1], 0.0, 0.0)],
            axis: [V3::z(), V3::new(0.0, 0.0, -1.0)],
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
        let f2 = flank.direction * force;
        for (i, fi) in [-f2, f2].into_iter().enumerate() {
            let m = (flank.point - self.centre[i]).cross(&fi);
            let along = m.dot(&self.axis[i]);
            let tilt = self.axis[i] * -along + m;
            out.force[i] = fi;
            out.moment[i] = m;
            out.bearing_force[i] = -fi;
            out.bearing_moment[i] = -tilt;
        }
    }
}
