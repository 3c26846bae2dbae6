//! Functions of time used by drivers and applied loads.

use crate::error::{MbdError, Result};
use serde::{Deserialize, Serialize};

/// A scalar function of time with its derivative.
pub trait TimeLaw: Send + Sync + core::fmt::Debug {
    /// Value at `t`.
    fn value(&self, t: f64) -> f64;
    /// Time derivative at `t`.
    fn rate(&self, t: f64) -> f64;
}

/// `value` for all t.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Constant {
    /// The value.
    pub value: f64,
}

impl TimeLaw for Constant {
    fn value(&self, _t: f64) -> f64 {
        self.value
    }
    fn rate(&self, _t: f64) -> f64 {
        0.0
    }
}

/// `offset + slope · t` (e.g. a joint angle at constant speed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Linear {
    /// Value at t = 0.
    pub offset: f64,
    /// Rate.
    pub slope: f64,
}

impl TimeLaw for Linear {
    fn value(&self, t: f64) -> f64 {
        self.offset + self.slope * t
    }
    fn rate(&self, _t: f64) -> f64 {
        self.slope
    }
}

/// From `from` (before `t_start`) to `to` (after `t_start + duration`),
/// with a smooth cubic (C¹) transition in between.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ramp {
    /// Initial value.
    pub from: f64,
    /// Final value.
    pub to: f64,
    /// Start of the ramp \[s\].
    pub t_start: f64,
    /// Duration \[s\] (> 0).
    pub duration: f64,
}

impl TimeLaw for Ramp {
    fn value(&self, t: f64) -> f64 {
        let s = ((t - self.t_start) / self.duration).clamp(0.0, 1.0);
        self.from + (self.to - self.from) * s * s * (3.0 - 2.0 * s)
    }
    fn rate(&self, t: f64) -> f64 {
        let s = (t - self.t_start) / self.duration;
        if !(0.0..=1.0).contains(&s) {
            return 0.0;
        }
        (self.to - self.from) * 6.0 * s * (1.0 - s) / self.duration
    }
}

/// Piecewise-linear table, constant beyond its ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table {
    t: Vec<f64>,
    y: Vec<f64>,
}

impl Table {
    /// A table from strictly increasing times and values of equal length.
    pub fn new(t: Vec<f64>, y: Vec<f64>) -> Result<Self> {
        if t.len() != y.len() || t.is_empty() {
            return Err(MbdError::Dimension {
                what: "table values",
                expected: t.len(),
                got: y.len(),
            });
        }
        for w in t.windows(2) {
            if w[1] <= w[0] {
                return Err(MbdError::InvalidParameter {
                    name: "table time".into(),
                    value: w[1],
                    reason: "times must increase strictly",
                });
            }
        }
        Ok(Self { t, y })
    }

    fn segment(&self, t: f64) -> Option<usize> {
        if t <= self.t[0] || t >= self.t[self.t.len() - 1] {
            return None;
        }
        Some(self.t.partition_point(|&x| x <= t) - 1)
    }
}

impl TimeLaw for Table {
    fn value(&self, t: f64) -> f64 {
        match self.segment(t) {
            None if t <= self.t[0] => self.y[0],
            None => self.y[self.y.len() - 1],
            Some(k) => {
                let s = (t - self.t[k]) / (self.t[k + 1] - self.t[k]);
                self.y[k] + s * (self.y[k + 1] - self.y[k])
            }
        }
    }
    fn rate(&self, t: f64) -> f64 {
        match self.segment(t) {
            None => 0.0,
            Some(k) => (self.y[k + 1] - self.y[k]) / (self.t[k + 1] - self.t[k]),
        }
    }
}
