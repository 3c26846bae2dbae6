//! Checks of the options against the model, and how many fixed-interface
//! modes and residual vectors the selection asks for.

use clonk_fem::eigen::Want;
use clonk_fem::ShellModel;

use super::{ErrorContext, ReduceOptions};
use crate::error::CmsError;
use crate::ModeSelection;

/// The mode set to build.
#[derive(Clone, Copy, Debug)]
pub(super) struct ModePlan {
    /// Fixed-interface modes to keep, with a mode count (`None` with a
    /// frequency bound: every mode below it).
    pub fixed_count: Option<usize>,
    /// What the fixed-interface eigen solve is asked for.
    pub want: Want,
    /// Whether the residual inertia vectors join the interior basis.
    pub residual_vectors: bool,
}

impl ModePlan {
    /// Checks interfaces, outputs and damping, and derives the plan.
    ///
    /// With `Count(c)` and k interfaces (`nb = 6k` boundary DOFs) the basis
    /// has `nb − 6` elastic constraint modes, so `c − (nb − 6)`
    /// interior vectors are kept: with residual vectors `nb` of them are
    /// residual vectors, when `c` holds all of them (a count that small is
    /// a rigid-inertia or smoke-test reduction, kept as the plain basis).
    pub fn check(
        model: &ShellModel,
        opts: &ReduceOptions,
        err: &ErrorContext<'_>,
    ) -> Result<Self, CmsError> {
        check_nodes(model, opts, err)?;
        let nb = 6 * opts.interfaces.len();
        match opts.selection {
            ModeSelection::Count(c) => {
                let extra = nb - 6;
                if c < extra {
                    return Err(err.selection(format!(
                        "{} interfaces give {extra} elastic boundary modes; at least that many must be kept",
                        opts.interfaces.len()
                    )));
                }
                let residual_vectors = opts.residual_vectors && c >= extra + nb;
                let aug = if residual_vectors { nb } else { 0 };
                let n = c - extra - aug;
                Ok(Self {
                    fixed_count: Some(n),
                    want: Want::First(n),
                    residual_vectors,
                })
            }
            ModeSelection::MaxFrequency(f) => {
                if !(f.is_finite() && f > 0.0) {
                    return Err(err.selection("the frequency must be positive".into()));
                }
                Ok(Self {
                    fixed_count: None,
                    want: Want::below_hz(f),
                    residual_vectors: opts.residual_vectors,
                })
            }
        }
    }

    /// No fixed-interface mode is asked for (`Count` of the elastic
    /// constraint modes and residual vectors alone).
    pub fn no_fixed_interface_modes(&self) -> bool {
        matches!(self.want, Want::First(0))
    }

    /// The solver's `got` fixed-interface modes against a count.
    pub fn check_fixed_count(&self, got: usize, err: &ErrorContext<'_>) -> Result<(), CmsError> {
        match self.fixed_count {
            Some(n) if got != n => {
                Err(err.selection(format!("the eigen solver returned {got} of {n} modes")))
            }
            _ => Ok(()),
        }
    }

    /// With a count, all `nb` residual vectors must be independent of the
    /// fixed-interface modes (they stand in for `nb` of them).
    pub fn check_residual_count(
        &self,
        got: usize,
        nb: usize,
        err: &ErrorContext<'_>,
    ) -> Result<(), CmsError> {
        if self.fixed_count.is_some() && got < nb {
            return Err(err.selection(format!(
                "only {got} of the {nb} residual inertia vectors are independent of the fixed-interface modes; reduce without residual vectors"
            )));
        }
        Ok(())
    }
}

/// At least one interface, distinct interface names and masters, nodes in
/// the mesh, a damping ratio in [0, 1).
fn check_nodes(
    model: &ShellModel,
    opts: &ReduceOptions,
    err: &ErrorContext<'_>,
) -> Result<(), CmsError> {
    let nn = model.mesh.nodes.len();
    if opts.interfaces.is_empty() {
        return Err(err.node(
            "interfaces",
            "a superelement needs at least one interface".into(),
        ));
    }
    if !(opts.damping.is_finite() && (0.0..1.0).contains(&opts.damping)) {
        return Err(err.node(
            "damping",
            format!("modal damping ratio {} is not in [0, 1)", opts.damping),
        ));
    }
    for (i, (iname, node)) in opts.interfaces.iter().enumerate() {
        if *node >= nn {
            return Err(err.node(
                &format!("interface {iname}"),
                format!("master node index {node} is outside the mesh ({nn} nodes)"),
            ));
        }
        if opts.interfaces[..i]
            .iter()
            .any(|(n2, m2)| n2 == iname || m2 == node)
        {
            return Err(err.node(
                &format!("interface {iname}"),
                "name or master node used twice".into(),
            ));
        }
    }
    for (oname, node) in &opts.outputs {
        if *node >= nn {
            return Err(err.node(
                &format!("output {oname}"),
                format!("node index {node} is outside the mesh ({nn} nodes)"),
            ));
        }
    }
    Ok(())
}
