//! ISO 6336-1 method B: single-tooth stiffness c′, mesh stiffness c_γα,
//! c_γβ, and the contact geometry they need (transverse and overlap
//! contact ratios).

use crate::contact_lines::{ContactLines, StiffnessCurve, StiffnessVariation};
use crate::error::{require, GearError};
use crate::geometry::GearPairGeometry;

/// The nine coefficients C1..C9 of the minimum tooth-pair flexibility q′
/// (ISO 6336-1, method B), in mm·µm/N.
pub const Q_COEFFICIENTS: [f64; 9] = [
    0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182,
];

/// ISO's reference modulus of elasticity for steel (Pa).
pub const E_STEEL_ISO: f64 = 206e9;

/// ISO's measurement correction factor C_M.
pub const C_M: f64 = 0.8;

/// One ISO stiffness unit, N/(mm·µm), in SI (N/m²).
pub const ISO_STIFFNESS_UNIT: f64 = 1e9;

/// Every intermediate value of the ISO 6336-1 method B stiffness of a gear
/// pair, in SI units (stiffness per face width in N/m², i.e. N per m face
/// width per m deflection; 1 N/(mm·µm) = 1e9 N/m²; q′ in m²/N).
#[derive(Clone, Debug, PartialEq)]
pub struct MeshStiffness {
    /// Numbers of teeth z1, z2.
    pub teeth: [u32; 2],
    /// Transverse pressure angle α_t (rad).
    pub alpha_t: f64,
    /// Working transverse pressure angle α_wt (rad).
    pub alpha_wt: f64,
    /// Base helix angle β_b (rad).
    pub beta_b: f64,
    /// Transverse module m_t (m).
    pub transverse_module: f64,
    /// Reference diameters d1, d2 (m).
    pub reference_diameter: [f64; 2],
    /// Base diameters d_b1, d_b2 (m).
    pub base_diameter: [f64; 2],
    /// Tip diameters d_a1, d_a2 used (m).
    pub tip_diameter: [f64; 2],
    /// Working pitch diameters d_w1, d_w2 (m).
    pub working_diameter: [f64; 2],
    /// Reference centre distance a = m_t (z1 + z2) / 2 (m).
    pub reference_centre_distance: f64,
    /// Working centre distance a_w (m).
    pub centre_distance: f64,
    /// Transverse base pitch p_bt (m).
    pub base_pitch: f64,
    /// Axial pitch p_x (m); infinite for spur gears.
    pub axial_pitch: f64,
    /// Length of the path of contact g_α (m).
    pub path_of_contact: f64,
    /// Virtual numbers of teeth z_n1, z_n2.
    pub z_n: [f64; 2],
    /// Minimum tooth-pair flexibility q′ (m²/N).
    pub q_prime: f64,
    /// Theoretical single stiffness c′_th = 1/q′ (N/m²).
    pub c_th: f64,
    /// Measurement correction C_M.
    pub c_m: f64,
    /// Gear blank factor C_R.
    pub c_r: f64,
    /// Basic rack factor C_B.
    pub c_b: f64,
    /// Material factor E / E_steel (1 for steel on steel).
    pub material_factor: f64,
    /// Light-load factor [(F_t K_A / b) / 100 N/mm]^0.25, 1 above 100 N/mm.
    pub light_load_factor: f64,
    /// cos β.
    pub cos_beta: f64,
    /// Single stiffness c′ (N/m²), eq. (10) of seed 001.
    pub c_prime: f64,
    /// Transverse contact ratio ε_α.
    pub eps_alpha: f64,
    /// Overlap ratio ε_β.
    pub eps_beta: f64,
    /// Mean transverse mesh stiffness c_γα (N/m²).
    pub c_gamma_alpha: f64,
    /// c_γβ = 0.85 c_γα (N/m²), for the axial-direction calculations of ISO.
    pub c_gamma_beta: f64,
    /// Face width b (m).
    pub face_width: f64,
    /// Mean mesh stiffness c_γα · b (N/m) acting on the transverse line of
    /// action.
    pub k_mean: f64,
    /// Total normal backlash j_bn (m).
    pub backlash_normal: f64,
    /// Backlash along the transverse line of action j_bt = j_bn / cos β_b (m).
    pub backlash_transverse: f64,
    /// Contact lines of the pair (for L(t)).
    pub lines: ContactLines,
}

/// Involute function inv α = tan α − α.
pub fn involute(alpha: f64) -> f64 {
    alpha.tan() - alpha
}

/// Inverse involute by Newton's method from the small-angle start
/// α₀ = (3v)^(1/3); converges in a handful of steps for 0 < α < 60°.
pub fn inverse_involute(v: f64) -> f64 {
    let mut a = (3.0 * v).cbrt();
    for _ in 0..50 {
        let t = a.tan();
        let step = (t - a - v) / (t * t);
        a -= step;
        if step.abs() < 1e-15 {
            break;
        }
    }
    a
}

/// The transverse geometry of the pair that the stiffness needs (ISO 21771
/// relations), with the contact ratios.
struct TransverseGeometry {
    /// Base helix angle β_b (rad).
    beta_b: f64,
    /// Transverse pressure angle α_t (rad).
    alpha_t: f64,
    /// Transverse module m_t (m).
    mt: f64,
    /// Reference diameters (m).
    d: [f64; 2],
    /// Base diameters (m).
    db: [f64; 2],
    /// Reference centre distance (m).
    a: f64,
    /// Working transverse pressure angle α_wt (rad).
    alpha_wt: f64,
    /// Working centre distance (m).
    aw: f64,
    /// Tip diameters (m).
    da: [f64; 2],
    /// Transverse base pitch (m).
    p_bt: f64,
    /// Axial pitch (m), infinite for spur gears.
    p_x: f64,
    /// Length of the path of contact (m).
    g_alpha: f64,
    /// Transverse contact ratio.
    eps_alpha: f64,
    /// Overlap ratio.
    eps_beta: f64,
}

impl TransverseGeometry {
    fn of(g: &GearPairGeometry) -> Result<Self, GearError> {
        let pi = std::f64::consts::PI;
        let [z1, z2] = [f64::from(g.teeth[0]), f64::from(g.teeth[1])];
        let [x1, x2] = g.profile_shift;
        let mn = g.normal_module;
        let an = g.pressure_angle;
        let beta = g.helix_angle;
        let b = g.face_width;
        let beta_b = (beta.sin() * an.cos()).asin();
        let alpha_t = (an.tan() / beta.cos()).atan();
        let mt = mn / beta.cos();
        let d = [z1 * mt, z2 * mt];
        let db = [d[0] * alpha_t.cos(), d[1] * alpha_t.cos()];
        let a = mt * (z1 + z2) / 2.0;
        let (alpha_wt, aw) = match g.centre_distance {
            Some(aw) => {
                let c = a * alpha_t.cos() / aw;
                require(
                    c < 1.0,
                    "centre_distance",
                    aw,
                    "smaller than the base-circle sum allows",
                )?;
                (c.acos(), aw)
            }
            None => {
                let inv_wt = involute(alpha_t) + 2.0 * (x1 + x2) * an.tan() / (z1 + z2);
                require(
                    inv_wt > 0.0,
                    "profile_shift",
                    x1 + x2,
                    "sum too negative for a real working pressure angle",
                )?;
                let awt = inverse_involute(inv_wt);
                (awt, a * alpha_t.cos() / awt.cos())
            }
        };
        let da = g.tip_diameter.unwrap_or([
            d[0] + 2.0 * mn * (g.addendum + x1),
            d[1] + 2.0 * mn * (g.addendum + x2),
        ]);
        require(
            da[0] > db[0],
            "tip_diameter[0]",
            da[0],
            "not above the base diameter",
        )?;
        require(
            da[1] > db[1],
            "tip_diameter[1]",
            da[1],
            "not above the base diameter",
        )?;
        let p_bt = pi * mt * alpha_t.cos();
        let p_x = if beta > 0.0 {
            pi * mn / beta.sin()
        } else {
            f64::INFINITY
        };
        let g_alpha = 0.5
            * ((da[0] * da[0] - db[0] * db[0]).sqrt() + (da[1] * da[1] - db[1] * db[1]).sqrt())
            - aw * alpha_wt.sin();
        let eps_alpha = g_alpha / p_bt;
        if eps_alpha.is_nan() || eps_alpha < 1.0 {
            return Err(GearError::ContactRatioBelowOne {
                eps_alpha,
                g_alpha,
                base_pitch: p_bt,
            });
        }
        let eps_beta = b * beta.sin() / (pi * mn);

        Ok(Self {
            beta_b,
            alpha_t,
            mt,
            d,
            db,
            a,
            alpha_wt,
            aw,
            da,
            p_bt,
            p_x,
            g_alpha,
            eps_alpha,
            eps_beta,
        })
    }
}

/// The minimum flexibility of one tooth pair q′ (mm·µm/N, ISO 6336-1:2019
/// method B polynomial in the virtual teeth and the profile shifts).
fn minimum_flexibility(z_n: [f64; 2], profile_shift: [f64; 2]) -> Result<f64, GearError> {
    let [x1, x2] = profile_shift;
    let c = Q_COEFFICIENTS;
    let q_iso = c[0]
        + c[1] / z_n[0]
        + c[2] / z_n[1]
        + c[3] * x1
        + c[4] * x1 / z_n[0]
        + c[5] * x2
        + c[6] * x2 / z_n[1]
        + c[7] * x1 * x1
        + c[8] * x2 * x2;
    require(
        q_iso > 0.0,
        "profile_shift",
        x1,
        "q' polynomial not positive",
    )?;
    Ok(q_iso)
}

/// The correction factors of c′ (ISO 6336-1:2019 method B).
struct Corrections {
    /// Gear blank factor C_R.
    c_r: f64,
    /// Basic rack factor C_B.
    c_b: f64,
    /// E / E_steel.
    material_factor: f64,
    /// Light-load factor (1 above 100 N/mm).
    light_load_factor: f64,
}

impl Corrections {
    /// The factors of pair `g` with pinion reference diameter `d1` (m).
    fn of(g: &GearPairGeometry, d1: f64) -> Self {
        let b = g.face_width;
        let web = g.web_ratio.clamp(0.2, 1.2);
        let rim = g.rim_ratio.max(1.0);
        let c_r = 1.0 + web.ln() / (5.0 * (rim / 5.0).exp());
        let alpha_pn_deg = g.pressure_angle.to_degrees();
        let c_b = (1.0 + 0.5 * (1.2 - g.dedendum)) * (1.0 - 0.02 * (20.0 - alpha_pn_deg));
        let [e1, e2] = g.young_modulus;
        let material_factor = (2.0 * e1 * e2 / (e1 + e2)) / E_STEEL_ISO;
        let light_load_factor = match g.pinion_torque {
            Some(t1) => {
                // F_t K_A / b in N/mm.
                let ft = 2.0 * t1.abs() / d1;
                let w = ft * g.application_factor / b * 1e-3;
                if w < 100.0 {
                    (w / 100.0).powf(0.25)
                } else {
                    1.0
                }
            }
            None => 1.0,
        };
        Self {
            c_r,
            c_b,
            material_factor,
            light_load_factor,
        }
    }
}

impl MeshStiffness {
    /// Computes all ISO 6336-1 method B quantities of a gear pair.
    pub fn compute(g: &GearPairGeometry) -> Result<Self, GearError> {
        g.validate()?;
        let TransverseGeometry {
            beta_b,
            alpha_t,
            mt,
            d,
            db,
            a,
            alpha_wt,
            aw,
            da,
            p_bt,
            p_x,
            g_alpha,
            eps_alpha,
            eps_beta,
        } = TransverseGeometry::of(g)?;
        let [z1, z2] = [f64::from(g.teeth[0]), f64::from(g.teeth[1])];
        let beta = g.helix_angle;
        let b = g.face_width;

        // Virtual teeth and flexibility q′ (mm·µm/N in the ISO polynomial).
        let zv = beta_b.cos().powi(2) * beta.cos();
        let z_n = [z1 / zv, z2 / zv];
        let q_prime = minimum_flexibility(z_n, g.profile_shift)? / ISO_STIFFNESS_UNIT;
        let c_th = 1.0 / q_prime;
        let Corrections {
            c_r,
            c_b,
            material_factor,
            light_load_factor,
        } = Corrections::of(g, d[0]);
        let cos_beta = beta.cos();
        let c_prime = c_th * C_M * c_r * c_b * cos_beta * material_factor * light_load_factor;
        let c_gamma_alpha = c_prime * (0.75 * eps_alpha + 0.25);
        let c_gamma_beta = 0.85 * c_gamma_alpha;
        let dw = [2.0 * aw * z1 / (z1 + z2), 2.0 * aw * z2 / (z1 + z2)];
        let lines = ContactLines::new(eps_alpha, eps_beta, b, beta_b.cos(), p_x);
        Ok(Self {
            teeth: g.teeth,
            alpha_t,
            alpha_wt,
            beta_b,
            transverse_module: mt,
            reference_diameter: d,
            base_diameter: db,
            tip_diameter: da,
            working_diameter: dw,
            reference_centre_distance: a,
            centre_distance: aw,
            base_pitch: p_bt,
            axial_pitch: p_x,
            path_of_contact: g_alpha,
            z_n,
            q_prime,
            c_th,
            c_m: C_M,
            c_r,
            c_b,
            material_factor,
            light_load_factor,
            cos_beta,
            c_prime,
            eps_alpha,
            eps_beta,
            c_gamma_alpha,
            c_gamma_beta,
            face_width: b,
            k_mean: c_gamma_alpha * b,
            backlash_normal: g.backlash,
            backlash_transverse: g.backlash / beta_b.cos(),
            lines,
        })
    }

    /// The stiffness curve k(θ1) of this pair with mean c_γα b, mesh
    /// phase `phase` (mesh periods) at θ1 = 0.
    pub fn curve(&self, variation: StiffnessVariation, phase: f64) -> StiffnessCurve {
        StiffnessCurve {
            lines: self.lines,
            k_mean: self.k_mean,
            pinion_teeth: self.teeth[0],
            phase,
            variation,
        }
    }

    /// Base radii r_b1, r_b2 (m): the lever arms of the transverse
    /// line-of-action force, the R1, R2 of x = R1 φ1 − R2 φ2.
    pub fn base_radius(&self) -> [f64; 2] {
        [0.5 * self.base_diameter[0], 0.5 * self.base_diameter[1]]
    }
}
