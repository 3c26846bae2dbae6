//! Sensors (`[[sensor]]`): a quantity read at a part or marker, a joint,
//! a force element or a gear pair.

use super::{item, Scope, Validator};
use crate::diag::did_you_mean;
use crate::model::{Acquisition, Sensor, SensorQuantity, SensorTarget};
use crate::spec::{AcquisitionSpec, SensorSpec};
use crate::units::Dim;

impl Validator {
    /// The sensors that are complete, in file order.
    pub(super) fn sensors(&mut self, s: &Scope) -> Vec<Sensor> {
        s.file
            .sensors
            .iter()
            .filter_map(|x| self.sensor(s, x))
            .collect()
    }

    fn sensor(&mut self, s: &Scope, x: &SensorSpec) -> Option<Sensor> {
        let it = item("sensor", &x.name);
        let quantity = self.sensor_quantity(s, &it, x);
        let given = [x.at.is_some(), x.joint.is_some(), x.force.is_some()]
            .iter()
            .filter(|&&b| b)
            .count();
        if given != 1 {
            self.err(
                s.src,
                &x.name.span(),
                it.clone(),
                "give exactly one of `at` (part or marker), `joint` or `force`",
            );
            return None;
        }
        let target = self.sensor_target(s, &it, x);
        let direction = x
            .direction
            .as_ref()
            .and_then(|d| self.axis(s.src, &it, "direction", d));
        let acquisition = match (&x.acquisition, quantity) {
            (Some(a), Some(q)) => self.acquisition(s, &it, a, q),
            _ => None,
        };
        Some(Sensor {
            name: x.name.get_ref().clone(),
            quantity: quantity?,
            target: target?,
            direction,
            acquisition,
        })
    }

    /// The acquisition chain: a Butterworth low-pass (order 1..=8, default
    /// 2, cutoff > 0 required), gain (default 1), offset in the quantity's
    /// unit (default 0), delay ≥ 0 (default 0); all finite.
    fn acquisition(
        &mut self,
        s: &Scope,
        it: &str,
        a: &AcquisitionSpec,
        q: SensorQuantity,
    ) -> Option<Acquisition> {
        let src = s.src;
        let before = self.errors.len();
        let kind = a.filter.as_ref().map(|f| f.get_ref().as_str());
        let wants_filter = match kind {
            Some("butterworth") => true,
            Some("none") => false,
            Some(other) => {
                let hint = did_you_mean(other, ["butterworth", "none"])
                    .map(|c| format!("; did you mean `{c}`?"))
                    .unwrap_or_default();
                self.err(
                    src,
                    &a.filter.as_ref().unwrap().span(),
                    it.to_string(),
                    format!("unknown acquisition filter `{other}` (butterworth or none){hint}"),
                );
                false
            }
            // A cutoff or an order alone asks for the (only) filter.
            None => a.cutoff.is_some() || a.order.is_some(),
        };
        let order = match &a.order {
            Some(o) => {
                let n = *o.get_ref();
                if !(1..=8).contains(&n) {
                    self.err(
                        src,
                        &o.span(),
                        it.to_string(),
                        format!("acquisition `order` must be 1..=8, got {n}"),
                    );
                }
                n.clamp(1, 8) as u32
            }
            None => 2,
        };
        let cutoff = self.opt_quantity(src, it, "cutoff", &a.cutoff, Dim::FREQUENCY);
        if let (Some(fc), Some(c)) = (cutoff, &a.cutoff) {
            if fc <= 0.0 {
                self.err(
                    src,
                    &c.span,
                    it.to_string(),
                    format!("acquisition `cutoff` must be positive, got {fc} Hz"),
                );
            }
        }
        let filter = if wants_filter {
            match cutoff {
                Some(fc) => Some((order, fc)),
                None => {
                    if a.cutoff.is_none() {
                        let span = a
                            .filter
                            .as_ref()
                            .map(|f| f.span())
                            .or_else(|| a.order.as_ref().map(|o| o.span()))
                            .unwrap_or_default();
                        self.err(
                            src,
                            &span,
                            it.to_string(),
                            "an acquisition filter needs a `cutoff` frequency",
                        );
                    }
                    None
                }
            }
        } else {
            None
        };
        let delay_s = self
            .opt_quantity(src, it, "delay", &a.delay, Dim::TIME)
            .unwrap_or(0.0);
        if let (true, Some(d)) = (delay_s < 0.0, &a.delay) {
            self.err(
                src,
                &d.span,
                it.to_string(),
                format!("acquisition `delay` must not be negative, got {delay_s} s"),
            );
        }
        let gain = self
            .opt_quantity(src, it, "gain", &a.gain, Dim::NONE)
            .unwrap_or(1.0);
        let offset = self
            .opt_quantity(src, it, "offset", &a.offset, q.dim())
            .unwrap_or(0.0);
        if self.errors.len() > before {
            return None;
        }
        Some(Acquisition {
            filter,
            delay_s,
            gain,
            offset,
        })
    }

    /// The measured quantity, by name.
    fn sensor_quantity(&mut self, s: &Scope, it: &str, x: &SensorSpec) -> Option<SensorQuantity> {
        let q = SensorQuantity::ALL
            .iter()
            .find(|(n, _)| n == x.quantity.get_ref())
            .map(|q| q.1);
        if q.is_none() {
            let names = SensorQuantity::ALL.map(|q| q.0);
            let hint = did_you_mean(x.quantity.get_ref(), names)
                .map(|c| format!("; did you mean `{c}`?"))
                .unwrap_or_default();
            self.err(
                s.src,
                &x.quantity.span(),
                it.to_string(),
                format!("unknown quantity `{}`{hint}", x.quantity.get_ref()),
            );
        }
        q
    }

    /// What the sensor reads (exactly one of `at`, `joint`, `force` is
    /// given); `force` names a force element or a gear pair.
    fn sensor_target(&mut self, s: &Scope, it: &str, x: &SensorSpec) -> Option<SensorTarget> {
        if let Some(a) = &x.at {
            self.marker_ref(s, it, "`at`", a).map(SensorTarget::Marker)
        } else if let Some(j) = &x.joint {
            self.resolve(s.src, &s.names.joints, it, "`joint`", j)
                .map(SensorTarget::Joint)
        } else {
            let r = x.force.as_ref().unwrap();
            if let Some(&g) = s.names.gears.index.get(r.get_ref().as_str()) {
                Some(SensorTarget::GearPair(g))
            } else {
                self.resolve(s.src, &s.names.forces, it, "`force`", r)
                    .map(SensorTarget::Force)
            }
        }
    }
}
