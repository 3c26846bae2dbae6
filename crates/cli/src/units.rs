//! Command-line quantities: a number in SI, or a number with a unit
//! (`38.62mm`, `"12 kHz"`), converted by the model crate's unit parser.

use clonk_model::units::{parse_as, Dim};

/// Parse `text` as a quantity of dimension `dim`; a bare number is SI.
pub fn quantity(text: &str, dim: Dim, what: &str) -> Result<f64, String> {
    if let Ok(v) = text.trim().parse::<f64>() {
        return Ok(v);
    }
    parse_as(text, dim).map_err(|e| format!("{what} `{text}`: {e}"))
}
