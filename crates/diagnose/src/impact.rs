//! Impacts of a gear mesh with lash in a transient: contact-loss and impact
//! events, single-sided S(n) and double-sided D(n) classification, the
//! peak-to-peak (pinion) acceleration after each impact and the effective
//! root-sum-square severity (seed 000: Gurm et al., SAE 2007-01-2233,
//! Tables 4 and 5 and Fig. 15).
//!
//! # Contact state
//! From the relative mesh displacement `x = r₃θ₃ − r₄θ₄` and the total lash
//! `δ` (eq. 4 of the paper): drive-side contact for `x ≥ δ/2`, coast-side
//! contact for `x ≤ −δ/2`, clearance between. Or from a mesh force:
//! contact when `|F| > threshold`, the side given by the sign of `F`.
//! A state change counts only if the new state lasts at least `min_dwell`
//! (debouncing the chatter of a smoothed contact law); the event time is
//! the first sample of the new state.
//!
//! # Events and their classes
//! - a *contact loss*: contact → clearance;
//! - an *impact*: clearance → contact (a jump from one contact side to the
//!   other without a clearance sample counts as a loss and an impact at the
//!   same sample).
//!
//! # Rebounds
//! With a stiff mesh and little damping the teeth bounce: contact for a
//! fraction of a mesh-mode period, a few milliseconds of clearance, contact
//! again on the same flank. With `rebound > 0`, an impact on the same side
//! as the previous impact and less than `rebound` seconds after it is a
//! rebound of that impact (one clunk event; the contact loss before it is
//! dropped too) and is counted in [`Impact::rebounds`] of the first impact,
//! whose peak-to-peak window then runs over the rebounds. The default 0
//! keeps every flank closure an impact.
//!
//! # Classes
//! An impact on the side of the last contact is *single-sided* (S). One on
//! the other side opens a *double-sided* impact (D), "the meshing elements
//! pass into clearance and then impact on the opposite side, then come back
//! through clearance to impact a second time on the original side": the
//! next crossing impact back closes it. Single-sided bounces in between
//! count as S. A D still open at the end of the record counts as a D with
//! its second impact missing. The solution type is written as in Table 4,
//! `D(n)+S(m)` (`none` without impacts).
//!
//! # Severity
//! Peak-to-peak acceleration after an impact: `max a − min a` over
//! `[t_k, min(t_k + window, t_{k+1}))`, with `t_{k+1}` the next impact
//! ("as measured immediately after each impact"). The effective value
//! combining all impacts is the root of the sum of their squares (Fig. 15).

use serde::{Deserialize, Serialize};

use crate::error::{DiagnoseError, Result};

fn invalid(function: &'static str, reason: impl Into<String>) -> DiagnoseError {
    DiagnoseError::InvalidInput {
        function,
        reason: reason.into(),
    }
}

/// Side of the mesh in contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Side {
    /// `x ≥ δ/2` (or `F > 0`).
    Drive,
    /// `x ≤ −δ/2` (or `F < 0`).
    Coast,
}

/// The channel from which contact is judged.
#[derive(Debug, Clone, Copy)]
pub enum MeshSignal<'a> {
    /// Relative mesh displacement `x` (m, or any unit shared with `lash`)
    /// and the total lash `δ`.
    Displacement { x: &'a [f64], lash: f64 },
    /// Mesh force (N) and the force magnitude below which the teeth are
    /// taken as separated.
    Force { force: &'a [f64], threshold: f64 },
}

/// Analysis settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ImpactOptions {
    /// Shortest duration (s) of a state for a change into it to count.
    pub min_dwell: f64,
    /// Length (s) of the peak-to-peak window after an impact.
    pub window: f64,
    /// Same-side impacts less than this (s) after the previous impact are
    /// rebounds of it, not impacts of their own (0: no merging).
    pub rebound: f64,
}

impl Default for ImpactOptions {
    /// No debouncing; a 50 ms window (longer than the decay of the rig's
    /// 186–562 Hz mesh modes at 2.5–3 % damping, time constant ≈ 30 ms).
    fn default() -> Self {
        Self {
            min_dwell: 0.0,
            window: 0.05,
            rebound: 0.0,
        }
    }
}

/// The class of one impact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ImpactKind {
    /// Single-sided: on the side of the last contact.
    Single,
    /// First impact of double-sided impact `n` (1-based): the opposite side.
    DoubleFirst(usize),
    /// Second impact of double-sided impact `n`: back on the original side.
    DoubleSecond(usize),
}

/// One impact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Impact {
    /// Time of the first sample in contact (s).
    pub time: f64,
    /// Sample index.
    pub index: usize,
    pub side: Side,
    pub kind: ImpactKind,
    /// Peak-to-peak acceleration after the impact (NaN without an
    /// acceleration channel).
    pub peak_to_peak: f64,
    /// Rebounds merged into this impact (`ImpactOptions::rebound`).
    pub rebounds: usize,
}

/// One loss of contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactLoss {
    /// Time of the first sample in clearance (s).
    pub time: f64,
    pub index: usize,
    /// The side that was in contact.
    pub side: Side,
}

/// The impacts of one transient.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImpactAnalysis {
    /// Contact side at the first sample (`None`: started in clearance).
    pub initial: Option<Side>,
    pub losses: Vec<ContactLoss>,
    pub impacts: Vec<Impact>,
    /// Number of single-sided impacts (the m of S(m)).
    pub singles: usize,
    /// Number of double-sided impacts (the n of D(n)).
    pub doubles: usize,
    /// Table 4 notation, `D(n)+S(m)`, `S(m)`, `D(n)` or `none`.
    pub solution_type: String,
    /// Peak-to-peak values of the single-sided impacts in order (Table 5
    /// S1, S2, …).
    pub single_pp: Vec<f64>,
    /// Pairs (first, second) of the double-sided impacts (Table 5 D1, D2,
    /// …); `None` for a second impact that did not happen.
    pub double_pp: Vec<(f64, Option<f64>)>,
    /// √Σ pp² over all impacts (Fig. 15), NaN without acceleration.
    pub severity_rss: f64,
}

impl ImpactAnalysis {
    /// Sweep metrics `(name, unit, value)`: counts of single- and
    /// double-sided impacts, the largest peak-to-peak acceleration, the RSS
    /// severity and the time of the first impact (NaN where undefined).
    /// Units assume an angular acceleration channel.
    pub fn metrics(&self) -> Vec<(&'static str, &'static str, f64)> {
        let pp_max = self
            .impacts
            .iter()
            .map(|i| i.peak_to_peak)
            .fold(f64::NAN, f64::max);
        vec![
            ("impacts_single", "1", self.singles as f64),
            ("impacts_double", "1", self.doubles as f64),
            ("pp_accel_max", "rad/s^2", pp_max),
            ("effective_pp_accel", "rad/s^2", self.severity_rss),
            (
                "first_impact_time",
                "s",
                self.impacts.first().map_or(f64::NAN, |i| i.time),
            ),
        ]
    }
}

/// Table 4 notation for `doubles` double- and `singles` single-sided
/// impacts.
pub fn solution_type(doubles: usize, singles: usize) -> String {
    match (doubles, singles) {
        (0, 0) => "none".to_string(),
        (0, s) => format!("S({s})"),
        (d, 0) => format!("D({d})"),
        (d, s) => format!("D({d})+S({s})"),
    }
}

/// Effective peak-to-peak value of several impacts: `√Σ pp²` (Fig. 15).
pub fn severity_rss(peak_to_peak: &[f64]) -> f64 {
    peak_to_peak.iter().map(|v| v * v).sum::<f64>().sqrt()
}

fn raw_states(mesh: &MeshSignal<'_>, n: usize) -> Result<Vec<Option<Side>>> {
    const F: &str = "impact::classify";
    match *mesh {
        MeshSignal::Displacement { x, lash } => {
            if x.len() != n {
                return Err(invalid(
                    F,
                    format!("{n} times but {} displacements", x.len()),
                ));
            }
            if !(lash > 0.0 && lash.is_finite()) {
                return Err(invalid(F, format!("lash {lash} must be > 0")));
            }
            x.iter()
                .enumerate()
                .map(|(i, &v)| {
                    if !v.is_finite() {
                        Err(invalid(F, format!("displacement {i} is {v}")))
                    } else if v >= 0.5 * lash {
                        Ok(Some(Side::Drive))
                    } else if v <= -0.5 * lash {
                        Ok(Some(Side::Coast))
                    } else {
                        Ok(None)
                    }
                })
                .collect()
        }
        MeshSignal::Force { force, threshold } => {
            if force.len() != n {
                return Err(invalid(F, format!("{n} times but {} forces", force.len())));
            }
            if !(threshold >= 0.0 && threshold.is_finite()) {
                return Err(invalid(F, format!("threshold {threshold} must be ≥ 0")));
            }
            force
                .iter()
                .enumerate()
                .map(|(i, &v)| {
                    if !v.is_finite() {
                        Err(invalid(F, format!("force {i} is {v}")))
                    } else if v > threshold {
                        Ok(Some(Side::Drive))
                    } else if v < -threshold {
                        Ok(Some(Side::Coast))
                    } else {
                        Ok(None)
                    }
                })
                .collect()
        }
    }
}

/// Find the contact-loss and impact events of a transient and classify
/// them; `accel` (the pinion's angular acceleration, same samples as
/// `time`) gives the peak-to-peak values.
pub fn classify(
    time: &[f64],
    mesh: MeshSignal<'_>,
    accel: Option<&[f64]>,
    options: &ImpactOptions,
) -> Result<ImpactAnalysis> {
    const F: &str = "impact::classify";
    let n = time.len();
    if n < 2 {
        return Err(invalid(F, format!("{n} samples; need at least 2")));
    }
    if let Some(i) = time
        .windows(2)
        .position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
    {
        return Err(invalid(
            F,
            format!("time not strictly increasing at sample {}", i + 1),
        ));
    }
    if let Some(a) = accel {
        if a.len() != n {
            return Err(invalid(
                F,
                format!("{n} times but {} accelerations", a.len()),
            ));
        }
    }
    if !(options.min_dwell >= 0.0 && options.window > 0.0 && options.rebound >= 0.0) {
        return Err(invalid(
            F,
            format!(
                "min_dwell {} and rebound {} must be ≥ 0 and window {} > 0",
                options.min_dwell, options.rebound, options.window
            ),
        ));
    }
    let raw = raw_states(&mesh, n)?;

    // Debounced state changes: (sample index, new state).
    let mut changes: Vec<(usize, Option<Side>)> = Vec::new();
    let mut current = raw[0];
    let mut i = 1;
    while i < n {
        if raw[i] == current {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < n && raw[j] == raw[i] {
            j += 1;
        }
        let lasts = if j < n {
            time[j] - time[i]
        } else {
            f64::INFINITY
        };
        if lasts >= options.min_dwell {
            current = raw[i];
            changes.push((i, current));
        }
        i = j;
    }

    let mut losses = Vec::new();
    let mut hits: Vec<(usize, Side)> = Vec::new();
    let mut state = raw[0];
    for &(k, s) in &changes {
        match (state, s) {
            (Some(a), None) => losses.push(ContactLoss {
                time: time[k],
                index: k,
                side: a,
            }),
            (None, Some(b)) => hits.push((k, b)),
            (Some(a), Some(b)) if a != b => {
                losses.push(ContactLoss {
                    time: time[k],
                    index: k,
                    side: a,
                });
                hits.push((k, b));
            }
            _ => {}
        }
        state = s;
    }

    // Rebounds: a same-side impact soon after the previous one joins it.
    let mut rebounds = vec![0usize; hits.len()];
    if options.rebound > 0.0 && !hits.is_empty() {
        let mut kept: Vec<(usize, Side)> = vec![hits[0]];
        let mut kept_rebounds = vec![0usize];
        for w in hits.windows(2) {
            let ((k0, s0), (k1, s1)) = (w[0], w[1]);
            if s1 == s0 && time[k1] - time[k0] < options.rebound {
                *kept_rebounds.last_mut().unwrap() += 1;
                losses.retain(|l| !(l.index > k0 && l.index <= k1));
            } else {
                kept.push(w[1]);
                kept_rebounds.push(0);
            }
        }
        hits = kept;
        rebounds = kept_rebounds;
    }

    // Classification.
    let mut last = raw[0];
    let mut open: Option<usize> = None;
    let mut doubles = 0usize;
    let mut impacts = Vec::with_capacity(hits.len());
    for (h, &(k, side)) in hits.iter().enumerate() {
        let kind = match last {
            Some(prev) if prev != side => match open {
                None => {
                    doubles += 1;
                    open = Some(doubles);
                    ImpactKind::DoubleFirst(doubles)
                }
                Some(d) => {
                    open = None;
                    ImpactKind::DoubleSecond(d)
                }
            },
            _ => ImpactKind::Single,
        };
        impacts.push(Impact {
            time: time[k],
            index: k,
            side,
            kind,
            peak_to_peak: f64::NAN,
            rebounds: rebounds[h],
        });
        last = Some(side);
    }
    if let Some(a) = accel {
        for m in 0..impacts.len() {
            let t0 = impacts[m].time;
            let t_end = impacts
                .get(m + 1)
                .map_or(f64::INFINITY, |x| x.time)
                .min(t0 + options.window);
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for s in impacts[m].index..n {
                if time[s] >= t_end {
                    break;
                }
                lo = lo.min(a[s]);
                hi = hi.max(a[s]);
            }
            impacts[m].peak_to_peak = hi - lo;
        }
    }
    let singles = impacts
        .iter()
        .filter(|x| x.kind == ImpactKind::Single)
        .count();
    let single_pp = impacts
        .iter()
        .filter(|x| x.kind == ImpactKind::Single)
        .map(|x| x.peak_to_peak)
        .collect();
    let mut double_pp: Vec<(f64, Option<f64>)> = vec![(f64::NAN, None); doubles];
    for x in &impacts {
        match x.kind {
            ImpactKind::DoubleFirst(d) => double_pp[d - 1].0 = x.peak_to_peak,
            ImpactKind::DoubleSecond(d) => double_pp[d - 1].1 = Some(x.peak_to_peak),
            ImpactKind::Single => {}
        }
    }
    let pp: Vec<f64> = impacts.iter().map(|x| x.peak_to_peak).collect();
    Ok(ImpactAnalysis {
        initial: raw[0],
        losses,
        solution_type: solution_type(doubles, singles),
        impacts,
        singles,
        doubles,
        single_pp,
        double_pp,
        severity_rss: if accel.is_some() {
            severity_rss(&pp)
        } else {
            f64::NAN
        },
    })
}
