//! Load cases (`[[load_case]]`): duration, initial state, active forces,
//! initial speeds, output rate and integrator settings.

use super::{item, Scope, Validator};
use crate::diag::Source;
use crate::model::{InitialState, IntegratorSettings, LoadCase, StepMode};
use crate::spec::{IntegratorSpec, JointKind, LoadCaseSpec};
use crate::units::Dim;

/// The most output values a load case may record: samples (duration ×
/// output rate, plus the first) × channels (each sensor, and time). The
/// run allocates them up front; 2e8 values are 1.6 GB of f64.
pub const MAX_OUTPUT_SAMPLES: f64 = 2e8;

/// The output rate of a load case without `output_rate` (the simulation's
/// default).
const DEFAULT_OUTPUT_RATE: f64 = 1000.0;

/// Above this many integrator steps (duration / step limit) `check` warns:
/// at some µs of wall time per step such a run takes hours.
pub const STEP_COUNT_WARNING: f64 = 1e7;

/// `x` for a message: plain in the usual range, else in exponent form.
fn num(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

impl Validator {
    /// The load cases, in file order.
    pub(super) fn load_cases(&mut self, s: &Scope) -> Vec<LoadCase> {
        s.file
            .load_cases
            .iter()
            .map(|lc| self.load_case(s, lc))
            .collect()
    }

    fn load_case(&mut self, s: &Scope, lc: &LoadCaseSpec) -> LoadCase {
        let src = s.src;
        let it = item("load case", &lc.name);
        let duration = self.quantity(src, &it, "duration", &lc.duration, Dim::TIME);
        if let Some(d) = duration {
            if d <= 0.0 {
                self.err(
                    src,
                    &lc.duration.span,
                    it.clone(),
                    format!("duration must be positive, got {d} s"),
                );
            }
        }
        let initial = self.initial_state(src, &it, lc);
        let active = match &lc.forces {
            None => (0..s.file.forces.len()).collect(),
            Some(list) => list
                .iter()
                .filter_map(|r| self.resolve(src, &s.names.forces, &it, "`forces`", r))
                .collect(),
        };
        let speeds = self.initial_speeds(s, &it, lc);
        let output_rate =
            self.opt_quantity(src, &it, "output_rate", &lc.output_rate, Dim::FREQUENCY);
        if let (Some(r), Some(q)) = (output_rate, &lc.output_rate) {
            if r <= 0.0 {
                self.err(
                    src,
                    &q.span,
                    it.clone(),
                    format!("output_rate must be positive, got {r} Hz"),
                );
            }
        }
        let integrator = match &lc.integrator {
            Some(is) => self.integrator(src, &it, lc, is),
            None => IntegratorSettings::default(),
        };
        if let Some(d) = duration.filter(|&d| d > 0.0) {
            self.output_size(s, &it, lc, d, output_rate);
            self.step_count(src, &it, lc, d, &integrator);
        }
        LoadCase {
            name: lc.name.get_ref().clone(),
            duration: duration.unwrap_or(0.0),
            initial,
            forces: active,
            speeds,
            output_rate,
            integrator,
        }
    }

    /// The values the run will record, estimated before it allocates them;
    /// refused above [`MAX_OUTPUT_SAMPLES`] with the estimate and the limit.
    fn output_size(
        &mut self,
        s: &Scope,
        it: &str,
        lc: &LoadCaseSpec,
        duration: f64,
        rate: Option<f64>,
    ) {
        let r = rate.unwrap_or(DEFAULT_OUTPUT_RATE);
        if r <= 0.0 {
            return;
        }
        let channels = s.file.sensors.len() + 1;
        let samples = (duration * r).ceil() + 1.0;
        let values = samples * channels as f64;
        if values > MAX_OUTPUT_SAMPLES {
            let span = match &lc.output_rate {
                Some(q) => q.span.clone(),
                None => lc.duration.span.clone(),
            };
            let rate_text = if rate.is_some() {
                format!("{} Hz", num(r))
            } else {
                format!("{} Hz (the default)", num(r))
            };
            let d = num(duration);
            self.err(
                s.src,
                &span,
                it.to_string(),
                format!(
                    "the run would record {values:.3e} values ({d} s × {rate_text} = {samples:.3e} samples × {channels} channels: the sensors and time), more than the limit of {MAX_OUTPUT_SAMPLES:.0e}; lower `output_rate` or `duration`"
                ),
            );
        }
    }

    /// Warns when the step limit makes the run take more than
    /// [`STEP_COUNT_WARNING`] steps.
    fn step_count(
        &mut self,
        src: &Source,
        it: &str,
        lc: &LoadCaseSpec,
        duration: f64,
        integ: &IntegratorSettings,
    ) {
        let Some(is) = &lc.integrator else { return };
        let (h, key, q) = match integ.mode {
            StepMode::Fixed => (integ.step, "step", &is.step),
            StepMode::Adaptive => (integ.max_step, "max_step", &is.max_step),
        };
        let (Some(h), Some(q)) = (h, q) else { return };
        if h <= 0.0 {
            return;
        }
        let steps = duration / h;
        if steps > STEP_COUNT_WARNING {
            self.warn(
                src,
                &q.span,
                it.to_string(),
                format!(
                    "`integrator.{key}` = {} s over {} s means at least {steps:.3e} steps (warning above {STEP_COUNT_WARNING:.0e}); the run may take hours",
                    num(h),
                    num(duration)
                ),
            );
        }
    }

    /// `initial`: `assembled` (default), `static` or `given`.
    fn initial_state(&mut self, src: &Source, it: &str, lc: &LoadCaseSpec) -> InitialState {
        match lc
            .initial
            .as_ref()
            .map(|s| (s.get_ref().as_str(), s.span()))
        {
            None | Some(("assembled", _)) => InitialState::Assembled,
            Some(("static", _)) => InitialState::Static,
            Some(("given", _)) => InitialState::Given,
            Some((other, span)) => {
                self.err(
                    src,
                    &span,
                    it.to_string(),
                    format!("`initial` is `assembled`, `static` or `given`, not `{other}`"),
                );
                InitialState::Assembled
            }
        }
    }

    /// `speed = [{ joint, value }, …]`: the initial rate of single-axis
    /// joints, a velocity for a translational joint, else an angular one.
    fn initial_speeds(&mut self, s: &Scope, it: &str, lc: &LoadCaseSpec) -> Vec<(usize, f64)> {
        let mut speeds = Vec::new();
        for sp in &lc.speeds {
            if let Some(ji) = self.single_joint(s, it, "speed.joint", &sp.joint) {
                let dim = if *s.file.joints[ji].kind.get_ref() == JointKind::Translational {
                    Dim::VELOCITY
                } else {
                    Dim::ANGULAR_VELOCITY
                };
                if let Some(v) = self.quantity(s.src, it, "speed.value", &sp.value, dim) {
                    speeds.push((ji, v));
                }
            }
        }
        speeds
    }

    /// `integrator = { … }`: the defaults with the given keys replaced; a
    /// fixed-step run needs its step.
    fn integrator(
        &mut self,
        src: &Source,
        it: &str,
        lc: &LoadCaseSpec,
        is: &IntegratorSpec,
    ) -> IntegratorSettings {
        let mut integ = IntegratorSettings::default();
        if let Some(r) = self.opt_quantity(src, it, "integrator.rho_inf", &is.rho_inf, Dim::NONE) {
            if !(0.0..=1.0).contains(&r) {
                self.err(
                    src,
                    &is.rho_inf.as_ref().unwrap().span,
                    it.to_string(),
                    format!("rho_inf must lie in [0, 1], got {r}"),
                );
            }
            integ.rho_inf = r;
        }
        integ.step = self.positive_time(src, it, "integrator.step", &is.step);
        integ.max_step = self.positive_time(src, it, "integrator.max_step", &is.max_step);
        if let Some(t) =
            self.opt_quantity(src, it, "integrator.tolerance", &is.tolerance, Dim::NONE)
        {
            if t <= 0.0 {
                self.err(
                    src,
                    &is.tolerance.as_ref().unwrap().span,
                    it.to_string(),
                    format!("integrator.tolerance must be positive, got {t}"),
                );
            }
            integ.tolerance = t;
        }
        if let Some(t) =
            self.opt_quantity(src, it, "integrator.newton_tol", &is.newton_tol, Dim::NONE)
        {
            if !(t > 0.0 && t < 1.0) {
                self.err(
                    src,
                    &is.newton_tol.as_ref().unwrap().span,
                    it.to_string(),
                    format!("newton_tol must lie in (0, 1), got {t}"),
                );
            }
            integ.newton_tol = Some(t);
        }
        if let Some(m) = &is.mode {
            integ.mode = match m.get_ref().as_str() {
                "fixed" => StepMode::Fixed,
                "adaptive" => StepMode::Adaptive,
                other => {
                    self.err(
                        src,
                        &m.span(),
                        it.to_string(),
                        format!("`integrator.mode` is `fixed` or `adaptive`, not `{other}`"),
                    );
                    StepMode::Adaptive
                }
            };
        }
        // (A step that is given but not positive is reported above.)
        if integ.mode == StepMode::Fixed && is.step.is_none() {
            self.err(
                src,
                &lc.name.span(),
                it.to_string(),
                "a fixed-step run needs `integrator.step`",
            );
        }
        integ
    }

    /// An optional step size: positive (a zero step never advances).
    fn positive_time(
        &mut self,
        src: &Source,
        it: &str,
        key: &str,
        q: &Option<crate::quantity::Quantity>,
    ) -> Option<f64> {
        let h = self.opt_quantity(src, it, key, q, Dim::TIME)?;
        if h <= 0.0 {
            self.err(
                src,
                &q.as_ref().unwrap().span,
                it.to_string(),
                format!("`{key}` must be positive, got {h} s"),
            );
            return None;
        }
        Some(h)
    }
}
