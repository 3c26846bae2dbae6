//! The crate's one error type.

/// Everything that can go wrong building or exporting a gear mesh.
///
/// Each variant names the input item (as spelled in the `[gear_pair]` table
/// where one exists) and the offending value in SI units.
#[derive(Debug, thiserror::Error)]
pub enum GearError {
    /// An input is outside its physical range.
    #[error("gear pair input `{item}` = {value:e}: {reason}")]
    InvalidInput {
        item: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// The transverse contact ratio is below one: the pair loses contact
    /// between two tooth pairs, the contact-line model does not apply.
    #[error(
        "transverse contact ratio eps_alpha = {eps_alpha:.4} < 1 (path of contact g_alpha = {g_alpha:e} m, \
         base pitch p_bt = {base_pitch:e} m): teeth lose contact; check tip diameters and centre distance"
    )]
    ContactRatioBelowOne {
        eps_alpha: f64,
        g_alpha: f64,
        base_pitch: f64,
    },
    /// The coefficient of restitution cannot be reached by the Hunt-Crossley
    /// calibration (it must lie in (0, 1]).
    #[error("contact law: coefficient of restitution e = {restitution} must lie in (0, 1]")]
    Restitution { restitution: f64 },
    /// Writing the stiffness curve failed at `line` of the CSV (1-based;
    /// line 1 is the header).
    #[error("writing the stiffness curve failed at CSV line {line}: {source}")]
    Io {
        line: usize,
        #[source]
        source: std::io::Error,
    },
}

pub(crate) fn require(
    ok: bool,
    item: &'static str,
    value: f64,
    reason: &'static str,
) -> Result<(), GearError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(GearError::InvalidInput {
            item,
            value,
            reason,
        })
    }
}
