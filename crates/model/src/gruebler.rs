//! Gruebler–Kutzbach bookkeeping of a model's degrees of freedom.
//!
//! DOF = Σ kept modes + 6 · (moving parts) − Σ constraint equations, the
//! count of seed 001 section 2: (91 + 60 + 85) + 6 (35 − 1) − 193 = 247.
//! Moving parts are all parts but the ground; a flexible part counts its
//! floating frame (6) plus its modal coordinates. The count ignores
//! redundancy: a constraint set whose Jacobian is rank deficient (a planar
//! four-bar of revolutes) has more DOFs than Gruebler says; the rank check
//! of the multibody solver names such equations.

use crate::model::Model;
use crate::spec::JointKind;
use std::collections::BTreeMap;
use std::fmt;

/// Modes of one flexible part.
#[derive(Clone, Debug, PartialEq)]
pub struct FlexibleEntry {
    pub part: String,
    pub component: String,
    /// Kept modes; `None` when only `fmax` is given and the count is known
    /// only after reduction.
    pub modes: Option<usize>,
    pub fmax: Option<f64>,
}

/// The bookkeeping that `clonk check` prints.
#[derive(Clone, Debug, PartialEq)]
pub struct Bookkeeping {
    pub parts: usize,
    pub moving_parts: usize,
    pub flexible: Vec<FlexibleEntry>,
    /// Per joint kind: (joints, equations).
    pub joints: BTreeMap<JointKind, (usize, usize)>,
    pub couplers: usize,
    pub motions: usize,
    pub constraint_equations: usize,
    /// `None` if a flexible component's mode count is not yet known.
    pub dof: Option<i64>,
}

impl Bookkeeping {
    pub fn of(model: &Model) -> Bookkeeping {
        let moving = model.parts.iter().filter(|p| !p.ground).count();
        let flexible: Vec<FlexibleEntry> = model
            .parts
            .iter()
            .filter_map(|p| {
                let c = &model.components[p.component?];
                Some(FlexibleEntry {
                    part: p.name.clone(),
                    component: c.name.clone(),
                    modes: c.modes.count,
                    fmax: c.modes.fmax,
                })
            })
            .collect();
        let mut joints: BTreeMap<JointKind, (usize, usize)> = BTreeMap::new();
        for j in &model.joints {
            let e = joints.entry(j.kind).or_default();
            e.0 += 1;
            e.1 += j.kind.constraint_count();
        }
        let couplers = model.couplers.len();
        let motions = model.motions.len();
        let constraint_equations = joints.values().map(|v| v.1).sum::<usize>() + couplers + motions;
        let modes: Option<usize> = flexible.iter().map(|f| f.modes).sum();
        let dof = modes.map(|m| m as i64 + 6 * moving as i64 - constraint_equations as i64);
        Bookkeeping {
            parts: model.parts.len(),
            moving_parts: moving,
            flexible,
            joints,
            couplers,
            motions,
            constraint_equations,
            dof,
        }
    }
}

impl Bookkeeping {
    /// A warning when the count cannot be the mobility: fewer than zero
    /// degrees of freedom means some constraint equations are redundant.
    pub fn note(&self) -> Option<String> {
        match self.dof {
            Some(d) if d < 0 => Some(format!(
                "note: the count is {d}, below zero, so at least {} constraint equations are redundant (a planar loop of \
                 revolutes, for one, repeats 3 out-of-plane equations per loop); the true mobility needs the rank of the \
                 constraint Jacobian",
                -d
            )),
            _ => None,
        }
    }
}

impl fmt::Display for Bookkeeping {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "parts: {} ({} moving, 1 ground)",
            self.parts, self.moving_parts
        )?;
        let rigid = self.moving_parts - self.flexible.len();
        writeln!(
            f,
            "  rigid moving parts        {rigid:>4} × 6 = {:>5}",
            rigid * 6
        )?;
        writeln!(
            f,
            "  flexible parts (frame)    {:>4} × 6 = {:>5}",
            self.flexible.len(),
            self.flexible.len() * 6
        )?;
        let mut total_modes = 0;
        for fl in &self.flexible {
            match fl.modes {
                Some(n) => {
                    total_modes += n;
                    writeln!(
                        f,
                        "  modes of {:<24} {n:>10}",
                        format!("{} ({})", fl.part, fl.component)
                    )?;
                }
                None => writeln!(
                    f,
                    "  modes of {:<24} {:>10}",
                    format!("{} ({})", fl.part, fl.component),
                    format!(
                        "≤ {:.0} Hz, count after reduction",
                        fl.fmax.unwrap_or(f64::NAN)
                    )
                )?,
            }
        }
        writeln!(
            f,
            "  coordinates               {:>17}",
            6 * self.moving_parts + total_modes
        )?;
        writeln!(f, "constraints:")?;
        for (k, (n, e)) in &self.joints {
            writeln!(
                f,
                "  {:<14} {n:>4} × {} = {e:>5}",
                k.as_str(),
                k.constraint_count()
            )?;
        }
        if self.couplers > 0 {
            writeln!(
                f,
                "  {:<14} {:>4} × 1 = {:>5}",
                "coupler", self.couplers, self.couplers
            )?;
        }
        if self.motions > 0 {
            writeln!(
                f,
                "  {:<14} {:>4} × 1 = {:>5}",
                "motion", self.motions, self.motions
            )?;
        }
        writeln!(
            f,
            "  total equations           {:>17}",
            self.constraint_equations
        )?;
        match self.dof {
            Some(d) => {
                write!(f, "degrees of freedom: {d}")?;
                if let Some(n) = self.note() {
                    write!(f, "\n{n}")?;
                }
                Ok(())
            }
            None => write!(
                f,
                "degrees of freedom: unknown until every flexible component's mode count is known (run `clonk reduce`)"
            ),
        }
    }
}
