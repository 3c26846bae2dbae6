//! The gear pair as the model file describes it, in SI units.

use crate::error::{require, GearError};

/// Geometry and ISO 6336 data of one external cylindrical gear pair.
///
/// SI units: lengths in m, angles in rad, moduli of elasticity in Pa,
/// torque in N·m. Index 0 is the pinion (the driving gear in the drive
/// direction), index 1 the wheel. `Default` is the second gear set of the
/// project's proposed seed-001 gearbox ([`crate::canonical::seed001_second`];
/// assumptions except the backlash, models/gear_second.toml gives each
/// number's provenance).
#[derive(Clone, Debug, PartialEq)]
pub struct GearPairGeometry {
    /// Numbers of teeth z1, z2.
    pub teeth: [u32; 2],
    /// Normal module m_n (m).
    pub normal_module: f64,
    /// Normal pressure angle α_n (rad); also the basic-rack angle α_Pn.
    pub pressure_angle: f64,
    /// Reference helix angle β (rad), 0 for spur gears.
    pub helix_angle: f64,
    /// Profile shift coefficients x1, x2.
    pub profile_shift: [f64; 2],
    /// Common face width b (m).
    pub face_width: f64,
    /// Working centre distance a_w (m); `None`: the zero-backlash distance
    /// that follows from the profile shifts.
    pub centre_distance: Option<f64>,
    /// Tip diameters d_a1, d_a2 (m); `None`: d + 2 m_n (h_aP* + x).
    pub tip_diameter: Option<[f64; 2]>,
    /// Addendum of the basic rack h_aP / m_n (used only for default tips).
    pub addendum: f64,
    /// Dedendum of the basic rack h_fP / m_n (enters C_B).
    pub dedendum: f64,
    /// Web thickness over face width b_s / b (1 for a solid blank).
    pub web_ratio: f64,
    /// Rim thickness over normal module s_R / m_n.
    pub rim_ratio: f64,
    /// Young's moduli E1, E2 (Pa); steel 206 GPa gives the ISO value.
    pub young_modulus: [f64; 2],
    /// Total normal backlash j_bn (m).
    pub backlash: f64,
    /// Nominal pinion torque (N·m) for the light-load correction of c';
    /// `None`: no correction.
    pub pinion_torque: Option<f64>,
    /// Application factor K_A of the light-load correction.
    pub application_factor: f64,
}

impl Default for GearPairGeometry {
    fn default() -> Self {
        let deg = std::f64::consts::PI / 180.0;
        Self {
            teeth: [23, 32],
            normal_module: 2.5e-3,
            pressure_angle: 20.0 * deg,
            helix_angle: 23.0 * deg,
            profile_shift: [0.163, -0.037],
            face_width: 20e-3,
            centre_distance: Some(75e-3),
            tip_diameter: None,
            addendum: 1.0,
            dedendum: 1.25,
            web_ratio: 1.0,
            rim_ratio: 5.0,
            young_modulus: [206e9, 206e9],
            backlash: 75e-6,
            pinion_torque: None,
            application_factor: 1.0,
        }
    }
}

impl GearPairGeometry {
    /// Checks every input for its physical range.
    pub fn validate(&self) -> Result<(), GearError> {
        let half_pi = std::f64::consts::FRAC_PI_2;
        for (item, z) in [("teeth[0]", self.teeth[0]), ("teeth[1]", self.teeth[1])] {
            require(z >= 5, item, f64::from(z), "fewer than 5 teeth")?;
        }
        require(
            self.normal_module > 0.0,
            "normal_module",
            self.normal_module,
            "must be positive",
        )?;
        require(
            self.pressure_angle > 0.0 && self.pressure_angle < 0.7,
            "pressure_angle",
            self.pressure_angle,
            "must lie in (0, 40 deg)",
        )?;
        require(
            self.helix_angle >= 0.0 && self.helix_angle < 0.8 * half_pi,
            "helix_angle",
            self.helix_angle,
            "must lie in [0, 72 deg); give the hand separately",
        )?;
        for (item, x) in [
            ("profile_shift[0]", self.profile_shift[0]),
            ("profile_shift[1]", self.profile_shift[1]),
        ] {
            require(x.abs() <= 1.5, item, x, "|x| above 1.5")?;
        }
        require(
            self.face_width > 0.0,
            "face_width",
            self.face_width,
            "must be positive",
        )?;
        if let Some(a) = self.centre_distance {
            require(a > 0.0, "centre_distance", a, "must be positive")?;
        }
        if let Some(da) = self.tip_diameter {
            require(da[0] > 0.0, "tip_diameter[0]", da[0], "must be positive")?;
            require(da[1] > 0.0, "tip_diameter[1]", da[1], "must be positive")?;
        }
        require(
            self.addendum > 0.0,
            "addendum",
            self.addendum,
            "must be positive",
        )?;
        require(
            self.dedendum > 0.0,
            "dedendum",
            self.dedendum,
            "must be positive",
        )?;
        require(
            self.web_ratio > 0.0,
            "web_ratio",
            self.web_ratio,
            "must be positive",
        )?;
        require(
            self.rim_ratio > 0.0,
            "rim_ratio",
            self.rim_ratio,
            "must be positive",
        )?;
        require(
            self.young_modulus[0] > 0.0,
            "young_modulus[0]",
            self.young_modulus[0],
            "must be positive",
        )?;
        require(
            self.young_modulus[1] > 0.0,
            "young_modulus[1]",
            self.young_modulus[1],
            "must be positive",
        )?;
        require(
            self.backlash >= 0.0,
            "backlash",
            self.backlash,
            "must not be negative",
        )?;
        if let Some(t) = self.pinion_torque {
            require(t.is_finite(), "pinion_torque", t, "must be finite")?;
        }
        require(
            self.application_factor > 0.0,
            "application_factor",
            self.application_factor,
            "must be positive",
        )?;
        Ok(())
    }
}
