//! Time laws (`law = { kind = "…", … }`) of motions and force elements.

use super::Validator;
use crate::diag::{did_you_mean, Source};
use crate::model::Law;
use crate::quantity::Quantity;
use crate::spec::LawSpec;
use crate::units::Dim;
use std::ops::Range;

/// The law being read: where it is, whose it is, and the dimension of its
/// values (a torque, an angle, …).
struct LawItem<'a> {
    src: &'a Source,
    owner: &'a str,
    spec: &'a LawSpec,
    /// The `kind` key and its span, where a missing key is reported.
    kind: &'a str,
    span: Range<usize>,
    dim: Dim,
}

impl Validator {
    /// The law of `owner` with values of dimension `dim`. `from` (default
    /// 0) is read for every kind, so its diagnostics come first.
    pub(super) fn law(
        &mut self,
        src: &Source,
        owner: &str,
        law: &LawSpec,
        dim: Dim,
    ) -> Option<Law> {
        let l = LawItem {
            src,
            owner,
            spec: law,
            kind: law.kind.get_ref().as_str(),
            span: law.kind.span(),
            dim,
        };
        let from = self.law_key_or(&l, "from", &law.from, dim, 0.0);
        match l.kind {
            "constant" => self
                .law_key(&l, "value", &law.value, dim)
                .map(Law::Constant),
            "ramp" => self.ramp_law(&l, from),
            "step" => self.step_law(&l, from),
            "release" => self.release_law(&l, from),
            "harmonic" => self.harmonic_law(&l),
            "table" => self.table_law(&l),
            other => {
                self.unknown_law(&l, other);
                None
            }
        }
    }

    /// A key the law's kind needs.
    fn law_key(&mut self, l: &LawItem, key: &str, q: &Option<Quantity>, d: Dim) -> Option<f64> {
        match q {
            Some(q) => self.quantity(l.src, l.owner, key, q, d),
            None => {
                self.err(
                    l.src,
                    &l.span,
                    l.owner.to_string(),
                    format!("a `{}` law needs `{key}`", l.kind),
                );
                None
            }
        }
    }

    /// A key with a default.
    fn law_key_or(
        &mut self,
        l: &LawItem,
        key: &str,
        q: &Option<Quantity>,
        d: Dim,
        default: f64,
    ) -> Option<f64> {
        q.as_ref()
            .map(|q| self.quantity(l.src, l.owner, key, q, d))
            .unwrap_or(Some(default))
    }

    /// `from` to `value` linearly over [t0, t1].
    fn ramp_law(&mut self, l: &LawItem, from: Option<f64>) -> Option<Law> {
        let to = self.law_key(l, "value", &l.spec.value, l.dim);
        let t0 = self.law_key_or(l, "t0", &l.spec.t0, Dim::TIME, 0.0);
        let t1 = self.law_key(l, "t1", &l.spec.t1, Dim::TIME);
        let (from, to, t0, t1) = (from?, to?, t0?, t1?);
        if t1 <= t0 {
            self.err(
                l.src,
                &l.span,
                l.owner.to_string(),
                format!("ramp ends (t1 = {t1} s) before it starts (t0 = {t0} s)"),
            );
            return None;
        }
        Some(Law::Ramp { from, to, t0, t1 })
    }

    /// `from` before t0, `value` after.
    fn step_law(&mut self, l: &LawItem, from: Option<f64>) -> Option<Law> {
        let to = self.law_key(l, "value", &l.spec.value, l.dim);
        let t0 = self.law_key_or(l, "t0", &l.spec.t0, Dim::TIME, 0.0);
        Some(Law::Step {
            from: from?,
            to: to?,
            t0: t0?,
        })
    }

    /// `from` to `value` (default 0) from t0 over the transition time t1.
    fn release_law(&mut self, l: &LawItem, from: Option<f64>) -> Option<Law> {
        let to = self.law_key_or(l, "value", &l.spec.value, l.dim, 0.0);
        let t0 = self.law_key_or(l, "t0", &l.spec.t0, Dim::TIME, 0.0);
        let tr = self.law_key(l, "t1", &l.spec.t1, Dim::TIME);
        let (from, to, t0, tr) = (from?, to?, t0?, tr?);
        if tr <= 0.0 {
            self.err(
                l.src,
                &l.span,
                l.owner.to_string(),
                "a release needs a positive transition time `t1`",
            );
            return None;
        }
        Some(Law::Release { from, to, t0, tr })
    }

    /// `value` sin(2π f t).
    fn harmonic_law(&mut self, l: &LawItem) -> Option<Law> {
        let a = self.law_key(l, "value", &l.spec.value, l.dim);
        let f = self.law_key(l, "frequency", &l.spec.frequency, Dim::FREQUENCY);
        Some(Law::Harmonic {
            amplitude: a?,
            frequency: f?,
        })
    }

    /// Piecewise linear through (`times`, `values`).
    fn table_law(&mut self, l: &LawItem) -> Option<Law> {
        let (src, owner) = (l.src, l.owner);
        let (Some(t), Some(y)) = (&l.spec.times, &l.spec.values) else {
            self.err(
                src,
                &l.span,
                owner.to_string(),
                "a `table` law needs `times` and `values`",
            );
            return None;
        };
        let n = t.si.len();
        let times = self.vector(src, owner, "times", t, Dim::TIME, n)?;
        let values = self.vector(src, owner, "values", y, l.dim, n);
        let Some(values) = values else {
            self.err(
                src,
                &y.span,
                owner.to_string(),
                format!("`values` must have as many entries as `times` ({n})"),
            );
            return None;
        };
        if n < 2 || times.windows(2).any(|w| w[1] <= w[0]) {
            self.err(
                src,
                &t.span,
                owner.to_string(),
                "`times` needs at least two strictly increasing entries",
            );
            return None;
        }
        Some(Law::Table { times, values })
    }

    fn unknown_law(&mut self, l: &LawItem, other: &str) {
        let kinds = ["constant", "ramp", "step", "table", "release", "harmonic"];
        let hint = did_you_mean(other, kinds)
            .map(|c| format!("; did you mean `{c}`?"))
            .unwrap_or_default();
        self.err(
            l.src,
            &l.span,
            l.owner.to_string(),
            format!(
                "unknown law kind `{other}` (one of {}){hint}",
                kinds.join(", ")
            ),
        );
    }
}
