//! A sweep of a model: load cases and model parameters over a grid, each
//! grid point a transient of the modified model measured by [`Metric`]s,
//! run through [`crate::sweep::run`] (parallel, sharded, one sweep file).
//!
//! Several load cases make a first grid axis named [`CASE_AXIS`] whose
//! values are the 0-based positions in the case list (the runs of seed 000
//! Table 4 are load cases: each run is a released mass with its own
//! measured initial friction torque, two force laws per run).

use clonk_model::Model;

use crate::metric::{evaluate, Metric};
use crate::sweep::{self, Axis, CaseOutcome, Grid, Shard, SweepSpec, SweepTable};

/// The grid axis of several load cases.
pub const CASE_AXIS: &str = "case";

/// What a model sweep runs, checked against the model before anything is
/// simulated.
#[derive(Debug, Clone)]
pub struct ModelSweep {
    model: Model,
    cases: Vec<String>,
    grid: Grid,
    metrics: Vec<Metric>,
    spec: SweepSpec,
    /// End time override \[s\] (at most each case's duration).
    duration: Option<f64>,
    /// Same-side impacts closer than this \[s\] are one impact.
    rebound: f64,
}

/// The settings of a model sweep as the user gives them.
#[derive(Debug, Clone, Default)]
pub struct SweepRequest {
    /// Load cases to run (at least one).
    pub cases: Vec<String>,
    /// Swept parameters, `PATH=v1,v2,…` or `PATH=start:stop:n` (SI values,
    /// paths of [`clonk_model::params`]).
    pub over: Vec<String>,
    /// Metric names ([`crate::metric`]).
    pub metrics: Vec<String>,
    /// End time override \[s\].
    pub duration: Option<f64>,
    /// Rebound merging window \[s\], ≥ 0.
    pub rebound: f64,
}

impl ModelSweep {
    /// Checks `req` against `model` (read from `model_file`): every case,
    /// parameter path and metric must exist, the rebound window be a time.
    /// The error says which argument is wrong and what is valid.
    pub fn new(model: &Model, model_file: &str, req: &SweepRequest) -> Result<Self, String> {
        let cases = check_cases(model, &req.cases)?;
        let mut axes = Vec::new();
        if cases.len() > 1 {
            axes.push(Axis {
                name: CASE_AXIS.to_string(),
                unit: "-".to_string(),
                values: (0..cases.len()).map(|i| i as f64).collect(),
            });
        }
        for o in &req.over {
            let x = Axis::parse(o).map_err(|e| e.to_string())?;
            if x.name == CASE_AXIS {
                return Err(format!(
                    "--over {o}: `{CASE_AXIS}` is the load-case axis; give the cases as --case A,B,…"
                ));
            }
            clonk_model::params::get(model, &x.name).map_err(|e| e.to_string())?;
            axes.push(x);
        }
        let grid = Grid::new(axes).map_err(|e| e.to_string())?;
        if !(req.rebound >= 0.0 && req.rebound.is_finite()) {
            return Err(format!("--rebound {}: must be a time ≥ 0 s", req.rebound));
        }
        // Sensor names and units, from the unmodified model (sensors are
        // the model's, the same for every load case).
        let sim = clonk_sim::build(model, &cases[0]).map_err(|e| e.to_string())?;
        let sensors: Vec<(String, String)> = sim
            .sensors
            .iter()
            .map(|s| (s.name.clone(), s.unit.to_string()))
            .collect();
        let mut metrics = Vec::new();
        let mut units = Vec::new();
        for m in &req.metrics {
            let (k, u) = Metric::parse(m, &sensors)?;
            metrics.push(k);
            units.push(u);
        }
        let spec = SweepSpec {
            base_model: model_file.to_string(),
            load_case: cases.join(","),
            grid: grid.clone(),
            metric_names: req.metrics.clone(),
            metric_units: units,
        };
        Ok(Self {
            model: model.clone(),
            cases,
            grid,
            metrics,
            spec,
            duration: req.duration,
            rebound: req.rebound,
        })
    }

    /// The grid's number of points.
    pub fn len(&self) -> usize {
        self.grid.len()
    }

    /// Whether the grid is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Runs the grid (or one shard of it) in parallel.
    pub fn run(&self, shard: Option<Shard>) -> crate::Result<SweepTable> {
        let names = self.grid.names();
        sweep::run(&self.spec, shard, |_c, values| {
            let (case, params, vals) = if self.cases.len() > 1 {
                (&self.cases[values[0] as usize], &names[1..], &values[1..])
            } else {
                (&self.cases[0], &names[..], values)
            };
            self.point(case, params, vals)
        })
    }

    /// One grid point: the modified model, its transient, its metrics.
    fn point(&self, case: &str, names: &[String], values: &[f64]) -> Result<CaseOutcome, String> {
        let mut m = self.model.clone();
        for (n, v) in names.iter().zip(values) {
            clonk_model::params::set(&mut m, n, *v).map_err(|e| e.to_string())?;
        }
        let mut sim = clonk_sim::build(&m, case).map_err(|e| e.to_string())?;
        let init = sim
            .initial_state()
            .map_err(|e| format!("initial state: {e}"))?;
        let t_end = self.duration.unwrap_or(sim.duration).min(sim.duration);
        let out =
            clonk_sim::run_until(&mut sim, &init, t_end, &mut |_| {}).map_err(|e| e.to_string())?;
        if let Some(f) = &out.failure {
            return Err(format!("solver stopped at t = {:.6} s: {}", f.t, f.reason));
        }
        Ok(CaseOutcome {
            metrics: evaluate(&self.metrics, &sim, &out, self.rebound)?,
            case_file: None,
        })
    }
}

/// The case list, each a load case of the model and none twice.
fn check_cases(model: &Model, cases: &[String]) -> Result<Vec<String>, String> {
    if cases.is_empty() {
        return Err("--case: no load case given".into());
    }
    for (i, c) in cases.iter().enumerate() {
        if model.load_case(c).is_none() {
            let names: Vec<&str> = model.load_cases.iter().map(|c| c.name.as_str()).collect();
            return Err(format!(
                "--case: no load case `{c}`; load cases: {}",
                names.join(", ")
            ));
        }
        if cases[..i].contains(c) {
            return Err(format!("--case: load case `{c}` given twice"));
        }
    }
    Ok(cases.to_vec())
}
