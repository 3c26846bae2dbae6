//! Total length of the lines of contact of a helical pair versus the
//! mesh phase, and the stiffness curve k(θ1) built on it (seed 001 eq. 11,
//! periodic at mesh frequency, eq. 12).

/// Contact-line geometry of a cylindrical pair in the plane of action.
///
/// The phase u = s / p_bt counts base pitches travelled along the path of
/// contact (s = r_b1 θ1, so one unit of u is one mesh period, 2π/z1 of
/// pinion rotation). Tooth pair j carries a contact line of length
/// (b / cos β_b) · φ(u + j) with
/// φ(u) = [min(u, ε_α) − max(u − ε_β, 0)]⁺ / ε_β: the part of the inclined
/// line inside the field of action, as a fraction of the full face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLines {
    /// Transverse contact ratio ε_α.
    pub eps_alpha: f64,
    /// Overlap ratio ε_β (0 for spur gears).
    pub eps_beta: f64,
    /// Face width b (m).
    pub face_width: f64,
    /// cos β_b.
    pub cos_beta_b: f64,
    /// Axial pitch p_x (m); infinite for spur gears.
    pub axial_pitch: f64,
    /// Number of tooth pairs that can overlap one period: ⌈ε_α + ε_β⌉.
    pairs: u32,
}

/// Below this overlap ratio the pair is treated as spur (a contact line
/// spans the full face at once).
const SPUR_EPS_BETA: f64 = 1e-9;

impl ContactLines {
    /// Contact lines for the given ratios and face data.
    pub fn new(
        eps_alpha: f64,
        eps_beta: f64,
        face_width: f64,
        cos_beta_b: f64,
        axial_pitch: f64,
    ) -> Self {
        let pairs = (eps_alpha + eps_beta).ceil().max(1.0) as u32;
        Self {
            eps_alpha,
            eps_beta,
            face_width,
            cos_beta_b,
            axial_pitch,
            pairs,
        }
    }

    /// Length of the longest single contact line b / cos β_b (m).
    pub fn full_line(&self) -> f64 {
        self.face_width / self.cos_beta_b
    }

    /// Total contact-line length L(u) (m) and its slope dL/du (m per mesh
    /// period) at phase u (any real; the function has period 1).
    #[inline]
    pub fn length_and_slope(&self, u: f64) -> (f64, f64) {
        let uf = u - u.floor();
        let ea = self.eps_alpha;
        let eb = self.eps_beta;
        let mut sum = 0.0;
        let mut slope = 0.0;
        if eb < SPUR_EPS_BETA {
            for j in 0..=self.pairs {
                let v = uf + f64::from(j);
                if v < ea {
                    sum += 1.0;
                }
            }
            return (sum * self.full_line(), 0.0);
        }
        for j in 0..=self.pairs {
            let v = uf + f64::from(j);
            let hi = v.min(ea);
            let lo = (v - eb).max(0.0);
            if hi > lo {
                sum += hi - lo;
                if v < ea {
                    slope += 1.0;
                }
                if v > eb {
                    slope -= 1.0;
                }
            }
        }
        let scale = self.full_line() / eb;
        (sum * scale, slope * scale)
    }

    /// Total contact-line length L(u) (m).
    pub fn length(&self, u: f64) -> f64 {
        self.length_and_slope(u).0
    }

    /// Mean length L̄ = ε_α b / cos β_b (m), exact for any ε_β.
    pub fn mean(&self) -> f64 {
        self.eps_alpha * self.full_line()
    }

    /// Closed-form minimum of L over a period (m), in terms of
    /// n_r = frac(ε_α), n_a = frac(ε_β): the lowest kink of the
    /// piecewise-linear L(u) (checked against the kinks in
    /// `tests/stiffness_curve.rs`).
    pub fn min_closed_form(&self) -> f64 {
        let b = self.face_width;
        let ea = self.eps_alpha;
        let nr = ea - ea.floor();
        if self.eps_beta < SPUR_EPS_BETA {
            return ea.floor() * b / self.cos_beta_b;
        }
        let na = self.eps_beta - self.eps_beta.floor();
        let px = self.axial_pitch;
        if na <= 1.0 - nr {
            (ea * b - na * nr * px) / self.cos_beta_b
        } else {
            (ea * b - (1.0 - na) * (1.0 - nr) * px) / self.cos_beta_b
        }
    }

    /// Closed-form maximum of L over a period (m), the highest kink of L(u)
    /// (see [`Self::min_closed_form`]).
    pub fn max_closed_form(&self) -> f64 {
        let b = self.face_width;
        let ea = self.eps_alpha;
        let nr = ea - ea.floor();
        if self.eps_beta < SPUR_EPS_BETA {
            return ea.ceil() * b / self.cos_beta_b;
        }
        let na = self.eps_beta - self.eps_beta.floor();
        (ea * b + (na * (1.0 - nr)).min(nr * (1.0 - na)) * self.axial_pitch) / self.cos_beta_b
    }
}

/// Whether the mesh stiffness follows the contact lines or is held at its
/// mean.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum StiffnessVariation {
    /// k(θ1) = k̄ · L(u) / L̄.
    #[default]
    ContactLines,
    /// k = k̄ (the ISO mean c_γα b).
    Mean,
}

/// The mesh stiffness along the transverse line of action versus pinion
/// roll angle: k(θ1) = k̄ · L(u) / L̄ with u = z1 θ1 / 2π + u0 and
/// k̄ = c_γα b, so that the mean over a mesh period is ISO's and L gives the
/// shape. (k = c′ · L literally would put the mean at c′ ε_α b / cos β_b,
/// above ISO's c′ (0.75 ε_α + 0.25) b.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StiffnessCurve {
    /// Contact-line geometry.
    pub lines: ContactLines,
    /// Mean stiffness k̄ (N/m).
    pub k_mean: f64,
    /// Pinion teeth z1.
    pub pinion_teeth: u32,
    /// Phase u0 at θ1 = 0 (in mesh periods).
    pub phase: f64,
    /// Varying or mean.
    pub variation: StiffnessVariation,
}

/// One sample of the stiffness curve.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StiffnessSample {
    /// Pinion roll angle θ1 (rad).
    pub roll_angle: f64,
    /// Mesh phase u (mesh periods).
    pub phase: f64,
    /// Total contact-line length L (m).
    pub line_length: f64,
    /// Stiffness k (N/m).
    pub stiffness: f64,
}

impl StiffnessCurve {
    /// One mesh period in pinion angle, 2π / z1 (rad).
    pub fn mesh_period(&self) -> f64 {
        std::f64::consts::TAU / f64::from(self.pinion_teeth)
    }

    /// Phase u at pinion angle θ1.
    #[inline]
    pub fn phase_at(&self, theta1: f64) -> f64 {
        theta1 / self.mesh_period() + self.phase
    }

    /// k(θ1) (N/m) and dk/dθ1 (N/m/rad).
    #[inline]
    pub fn stiffness(&self, theta1: f64) -> (f64, f64) {
        match self.variation {
            StiffnessVariation::Mean => (self.k_mean, 0.0),
            StiffnessVariation::ContactLines => {
                let (l, dl) = self.lines.length_and_slope(self.phase_at(theta1));
                let s = self.k_mean / self.lines.mean();
                (s * l, s * dl / self.mesh_period())
            }
        }
    }

    /// Fills `out` with samples evenly spaced over one mesh period starting
    /// at θ1 = 0 (the period's end point excluded).
    pub fn samples_into(&self, out: &mut [StiffnessSample]) {
        let n = out.len() as f64;
        let period = self.mesh_period();
        for (i, s) in out.iter_mut().enumerate() {
            let theta = period * i as f64 / n;
            let u = self.phase_at(theta);
            let (k, _) = self.stiffness(theta);
            *s = StiffnessSample {
                roll_angle: theta,
                phase: u,
                line_length: self.lines.length(u),
                stiffness: k,
            };
        }
    }

    /// `n` samples over one mesh period (see [`Self::samples_into`]).
    pub fn samples(&self, n: usize) -> Vec<StiffnessSample> {
        let mut v = vec![StiffnessSample::default(); n];
        self.samples_into(&mut v);
        v
    }
}
