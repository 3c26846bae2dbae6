//! Load cases (`[[load_case]]`): duration, initial state, active forces,
//! initial speeds, output rate and integrator settings.

use super::{item, Scope, Validator};
use crate::diag::Source;
use crate::model::{InitialState, IntegratorSettings, LoadCase, StepMode};
use crate::spec::{IntegratorSpec, JointKind, LoadCaseSpec};
use crate::units::Dim;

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
        let integrator = match &lc.integrator {
            Some(is) => self.integrator(src, &it, lc, is),
            None => IntegratorSettings::default(),
        };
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
        integ.step = self.opt_quantity(src, it, "integrator.step", &is.step, Dim::TIME);
        integ.max_step = self.opt_quantity(src, it, "integrator.max_step", &is.max_step, Dim::TIME);
        if let Some(t) =
            self.opt_quantity(src, it, "integrator.tolerance", &is.tolerance, Dim::NONE)
        {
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
        if integ.mode == StepMode::Fixed && integ.step.is_none() {
            self.err(
                src,
                &lc.name.span(),
                it.to_string(),
                "a fixed-step run needs `integrator.step`",
            );
        }
        integ
    }
}
