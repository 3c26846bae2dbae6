//! Sensors (`[[sensor]]`): a quantity read at a part or marker, a joint,
//! a force element or a gear pair.

use super::{item, Scope, Validator};
use crate::diag::did_you_mean;
use crate::model::{Sensor, SensorQuantity, SensorTarget};
use crate::spec::SensorSpec;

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
        Some(Sensor {
            name: x.name.get_ref().clone(),
            quantity: quantity?,
            target: target?,
            direction,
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
