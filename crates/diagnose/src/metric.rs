//! What a sweep measures of each run: the metric grammar of `clonk sweep
//! --metric` and its evaluation on a transient of a built model.
//!
//! - `impacts`: impacts in the run's contact-event log (all gear pairs)
//! - `impacts_single`, `impacts_double`, `pp_accel_max`,
//!   `effective_pp_accel`, `first_impact_time`, `solution_code`: the
//!   impact classification ([`crate::impact::classify`]) of the first
//!   mesh-force sensor, with the first angular-acceleration sensor for the
//!   peak-to-peak values; `solution_code` = 100·doubles + singles; a
//!   rebound window merges same-side bounces into one impact
//! - `pp:S<k>`, `pp:D<k>.1`, `pp:D<k>.2` (k ≥ 1): the peak-to-peak
//!   acceleration after the k-th single-sided impact, after the first
//!   (opposite-side) and the second impact of the k-th double-sided impact
//!   (seed 000 Table 5 columns S1…, D1…); NaN when there is no such impact
//! - `impact_gap_min`: shortest time between two impacts (after merging
//!   rebounds); `rebound_gap_max`: longest time between a merged rebound
//!   and the impact before it (NaN without rebounds). A rebound window
//!   between the two leaves the classification unchanged.
//! - `peak:<sensor>`: largest |value| of a sensor
//! - `final:<sensor>`: a sensor's last value

use clonk_model::model::SensorQuantity;
use clonk_sim::{RunOutput, Simulation};

use crate::impact::{classify, ImpactAnalysis, ImpactOptions, MeshSignal};

/// The classification metrics with their units, in the order of
/// [`ImpactAnalysis::metrics`] followed by `solution_code`.
const CLASSIFY: [(&str, &str); 6] = [
    ("impacts_single", "1"),
    ("impacts_double", "1"),
    ("pp_accel_max", "rad/s^2"),
    ("effective_pp_accel", "rad/s^2"),
    ("first_impact_time", "s"),
    ("solution_code", "1"),
];

/// One metric of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// Impacts in the event log.
    Impacts,
    /// Entry `k` of [`CLASSIFY`].
    Classify(usize),
    /// Peak-to-peak acceleration after one impact.
    Pp(PpOf),
    /// `impact_gap_min`.
    ImpactGapMin,
    /// `rebound_gap_max`.
    ReboundGapMax,
    /// Largest |value| of sensor `k` (model order).
    Peak(usize),
    /// Last value of sensor `k`.
    Final(usize),
}

/// Which impact a `pp:` metric follows (0-based counts).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PpOf {
    Single(usize),
    DoubleFirst(usize),
    DoubleSecond(usize),
}

impl Metric {
    /// Parses a metric name against the model's `sensors` (name, unit),
    /// returning the metric and the unit of its values.
    pub fn parse(name: &str, sensors: &[(String, String)]) -> Result<(Metric, String), String> {
        if name == "impacts" {
            return Ok((Metric::Impacts, "1".into()));
        }
        if let Some(k) = CLASSIFY.iter().position(|(n, _)| *n == name) {
            return Ok((Metric::Classify(k), CLASSIFY[k].1.into()));
        }
        if name == "impact_gap_min" {
            return Ok((Metric::ImpactGapMin, "s".into()));
        }
        if name == "rebound_gap_max" {
            return Ok((Metric::ReboundGapMax, "s".into()));
        }
        if let Some(spec) = name.strip_prefix("pp:") {
            return match parse_pp(spec) {
                Some(p) => Ok((Metric::Pp(p), "rad/s^2".into())),
                None => Err(format!(
                    "metric `{name}`: expected pp:S<k>, pp:D<k>.1 or pp:D<k>.2 with k ≥ 1"
                )),
            };
        }
        for (prefix, make) in [
            ("peak:", Metric::Peak as fn(usize) -> Metric),
            ("final:", Metric::Final as fn(usize) -> Metric),
        ] {
            if let Some(s) = name.strip_prefix(prefix) {
                return match sensors.iter().position(|x| x.0 == s) {
                    Some(k) => Ok((make(k), sensors[k].1.clone())),
                    None => Err(format!(
                        "metric `{name}`: no sensor `{s}`; sensors: {}",
                        sensors
                            .iter()
                            .map(|x| x.0.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )),
                };
            }
        }
        let mut valid: Vec<String> = vec!["impacts".into()];
        valid.extend(CLASSIFY.iter().map(|(n, _)| (*n).to_string()));
        valid.push("pp:S<k>, pp:D<k>.1, pp:D<k>.2".into());
        valid.push("impact_gap_min".into());
        valid.push("rebound_gap_max".into());
        valid.push("peak:<sensor>".into());
        valid.push("final:<sensor>".into());
        Err(format!(
            "unknown metric `{name}`; valid: {}",
            valid.join(", ")
        ))
    }

    fn needs_classification(self) -> bool {
        matches!(
            self,
            Metric::Classify(_) | Metric::Pp(_) | Metric::ImpactGapMin | Metric::ReboundGapMax
        )
    }
}

/// `S<k>`, `D<k>.1`, `D<k>.2` with k ≥ 1.
fn parse_pp(spec: &str) -> Option<PpOf> {
    let k1 = |s: &str| s.parse::<usize>().ok().filter(|&k| k >= 1).map(|k| k - 1);
    if let Some(k) = spec.strip_prefix('S') {
        return k1(k).map(PpOf::Single);
    }
    let d = spec.strip_prefix('D')?;
    if let Some(k) = d.strip_suffix(".1") {
        return k1(k).map(PpOf::DoubleFirst);
    }
    if let Some(k) = d.strip_suffix(".2") {
        return k1(k).map(PpOf::DoubleSecond);
    }
    None
}

/// The impact classification of a run, with the gap metrics.
struct Classified {
    analysis: ImpactAnalysis,
    /// [`CLASSIFY`] values.
    values: Vec<f64>,
    impact_gap_min: f64,
    rebound_gap_max: f64,
}

/// The values of `metrics` for run `out` of `sim`; `rebound` \[s\] merges
/// same-side impacts closer than it into one.
pub fn evaluate(
    metrics: &[Metric],
    sim: &Simulation,
    out: &RunOutput,
    rebound: f64,
) -> Result<Vec<f64>, String> {
    let classified = if metrics.iter().any(|m| m.needs_classification()) {
        Some(classify_run(sim, out, rebound)?)
    } else {
        None
    };
    let nan = f64::NAN;
    Ok(metrics
        .iter()
        .map(|k| match *k {
            Metric::Impacts => out.impacts() as f64,
            Metric::Classify(i) => classified.as_ref().map_or(nan, |c| c.values[i]),
            Metric::ImpactGapMin => classified.as_ref().map_or(nan, |c| c.impact_gap_min),
            Metric::ReboundGapMax => classified.as_ref().map_or(nan, |c| c.rebound_gap_max),
            Metric::Pp(p) => classified.as_ref().map_or(nan, |c| {
                let ia = &c.analysis;
                match p {
                    PpOf::Single(k) => ia.single_pp.get(k).copied().unwrap_or(nan),
                    PpOf::DoubleFirst(k) => ia.double_pp.get(k).map_or(nan, |d| d.0),
                    PpOf::DoubleSecond(k) => ia.double_pp.get(k).and_then(|d| d.1).unwrap_or(nan),
                }
            }),
            Metric::Peak(s) => out.channels[s].iter().fold(0.0f64, |a, x| a.max(x.abs())),
            Metric::Final(s) => out.channels[s].last().copied().unwrap_or(nan),
        })
        .collect())
}

/// Classifies the impacts of the first gear pair's mesh-force sensor, with
/// the first angular-acceleration sensor for the peak-to-peak values.
fn classify_run(sim: &Simulation, out: &RunOutput, rebound: f64) -> Result<Classified, String> {
    let force = sim
        .sensors
        .iter()
        .position(|s| s.quantity == SensorQuantity::Force && s.gear_pair() == Some(0))
        .ok_or("no mesh-force sensor of the first gear pair for the impact classification")?;
    let f = &out.channels[force];
    let fmax = f.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let mesh = || MeshSignal::Force {
        force: f,
        threshold: 1e-6 * fmax.max(1e-300),
    };
    let accel = sim
        .sensors
        .iter()
        .position(|s| s.quantity == SensorQuantity::AngularAcceleration)
        .map(|k| out.channels[k].as_slice());
    let ia = classify(
        &out.time,
        mesh(),
        accel,
        &ImpactOptions {
            rebound,
            ..ImpactOptions::default()
        },
    )
    .map_err(|e| e.to_string())?;
    let mut values: Vec<f64> = ia.metrics().iter().map(|x| x.2).collect();
    values.push(100.0 * ia.doubles as f64 + ia.singles as f64);
    let impact_gap_min = ia
        .impacts
        .windows(2)
        .map(|w| w[1].time - w[0].time)
        .fold(f64::NAN, f64::min);
    let rebound_gap_max = if rebound > 0.0 {
        let raw = classify(&out.time, mesh(), None, &ImpactOptions::default())
            .map_err(|e| e.to_string())?;
        raw.impacts
            .windows(2)
            .filter(|w| w[1].side == w[0].side && w[1].time - w[0].time < rebound)
            .map(|w| w[1].time - w[0].time)
            .fold(f64::NAN, f64::max)
    } else {
        f64::NAN
    };
    Ok(Classified {
        analysis: ia,
        values,
        impact_gap_min,
        rebound_gap_max,
    })
}
