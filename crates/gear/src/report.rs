//! What `clonk gear` prints: the ISO figures in ISO units, and the
//! stiffness curve as CSV.

use serde::Serialize;
use std::io::Write;

use crate::contact_lines::{StiffnessCurve, StiffnessSample};
use crate::error::GearError;
use crate::iso6336::{MeshStiffness, ISO_STIFFNESS_UNIT};

/// The `clonk gear --json` report. Keys as in the project DESIGN.md; units
/// are ISO's: lengths in mm, stiffness in N/(mm·µm), q′ in mm·µm/N.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GearReport {
    /// Virtual numbers of teeth z_n1, z_n2.
    pub z_n: [f64; 2],
    /// q′ (mm·µm/N).
    pub q_prime: f64,
    /// c′_th (N/(mm·µm)).
    pub c_th: f64,
    /// Gear blank factor.
    #[serde(rename = "C_R")]
    pub c_r: f64,
    /// Basic rack factor.
    #[serde(rename = "C_B")]
    pub c_b: f64,
    /// c′ (N/(mm·µm)).
    pub c_prime: f64,
    /// Transverse contact ratio.
    pub eps_alpha: f64,
    /// Overlap ratio.
    pub eps_beta: f64,
    /// c_γα (N/(mm·µm)).
    pub c_gamma_alpha: f64,
    /// c_γβ (N/(mm·µm)).
    pub c_gamma_beta: f64,
    /// Minimum total contact-line length (mm).
    #[serde(rename = "L_min")]
    pub l_min: f64,
    /// Mean total contact-line length (mm).
    #[serde(rename = "L_mean")]
    pub l_mean: f64,
    /// Maximum total contact-line length (mm).
    #[serde(rename = "L_max")]
    pub l_max: f64,
}

impl GearReport {
    /// Converts the SI intermediates to the report's ISO units.
    pub fn from_stiffness(s: &MeshStiffness) -> Self {
        let u = ISO_STIFFNESS_UNIT;
        Self {
            z_n: s.z_n,
            q_prime: s.q_prime * u,
            c_th: s.c_th / u,
            c_r: s.c_r,
            c_b: s.c_b,
            c_prime: s.c_prime / u,
            eps_alpha: s.eps_alpha,
            eps_beta: s.eps_beta,
            c_gamma_alpha: s.c_gamma_alpha / u,
            c_gamma_beta: s.c_gamma_beta / u,
            l_min: s.lines.min_closed_form() * 1e3,
            l_mean: s.lines.mean() * 1e3,
            l_max: s.lines.max_closed_form() * 1e3,
        }
    }
}

/// Writes `samples` points of the stiffness curve over one mesh period as
/// CSV with a header line: pinion roll angle (rad), mesh phase, total
/// contact-line length (mm), stiffness (N/m).
pub fn write_stiffness_csv<W: Write>(
    curve: &StiffnessCurve,
    samples: usize,
    mut writer: W,
) -> Result<(), GearError> {
    let io = |line| move |source| GearError::Io { line, source };
    writeln!(
        writer,
        "roll_angle_rad,phase,line_length_mm,stiffness_N_per_m"
    )
    .map_err(io(1))?;
    let period = curve.mesh_period();
    for i in 0..samples {
        let theta = period * i as f64 / samples as f64;
        let u = curve.phase_at(theta);
        let s = StiffnessSample {
            roll_angle: theta,
            phase: u,
            line_length: curve.lines.length(u),
            stiffness: curve.stiffness(theta).0,
        };
        writeln!(
            writer,
            "{:.9e},{:.9},{:.9},{:.9e}",
            s.roll_angle,
            s.phase,
            s.line_length * 1e3,
            s.stiffness
        )
        .map_err(io(i + 2))?;
    }
    writer.flush().map_err(io(samples + 1))?;
    Ok(())
}
