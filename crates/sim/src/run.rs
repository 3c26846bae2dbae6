//! Running a built model: transients sampled at the output rate, and the
//! linearised modes about the initial state.
//!
//! The transient integrates in chunks, one per output instant (the
//! generalized-α integrator lands exactly on each), and reads the sensors
//! and the gear contact states after each chunk. A solver failure keeps
//! every sample so far and is reported with its time and reason.
//!
//! Channels of sensors with an acquisition chain (`acquisition = { … }` of
//! a `[[sensor]]`) are passed through it once the run ends (also a failed
//! or interrupted one): Butterworth low-pass, gain, offset and delay of
//! `clonk_signal::acquisition`, on the output grid. So [`RunOutput::channels`]
//! of [`run_transient`] and [`run_until`], and the run file of
//! `clonk simulate`, hold the acquired signals, as a test rig records them;
//! [`Simulation::read_sensors_into`] and the modes stay ideal.

use crate::build::{BuildError, InitialValues, Simulation};
use clonk_gear::ContactState;
use clonk_mbd::{Dae, DaePoint, GenAlpha, SolverStats};

/// Wall time between progress reports from inside one output interval [s].
const PROGRESS_INTERVAL_S: f64 = 0.5;

static INTERRUPT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Asks every running transient of this process to stop after its current
/// step and keep its results, marked [`RunStatus::Interrupted`] (for a
/// signal handler).
pub fn request_interrupt() {
    INTERRUPT.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// Whether [`request_interrupt`] was called.
pub fn interrupt_requested() -> bool {
    INTERRUPT.load(std::sync::atomic::Ordering::Relaxed)
}

/// One entry of the event log.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Time \[s\] (the output instant at which it was seen).
    pub t: f64,
    /// `impact` (lash → flank), `lash_open` (flank → lash).
    pub kind: &'static str,
    /// Element name.
    pub element: String,
    /// Value: impact — approach speed |ẋ| \[m/s\] of the last sample in the
    /// lash; lash_open — 0.
    pub value: f64,
    /// Unit of `value`.
    pub unit: &'static str,
    /// Flank engaged (impacts): `drive` or `coast`.
    pub flank: &'static str,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunStatus {
    /// It reached the end time.
    Complete,
    /// The solver stopped before the end.
    Failed,
    /// The user stopped it (a signal) before the end.
    Interrupted,
}

impl RunStatus {
    /// The run file's `status` attribute.
    pub fn as_str(self) -> &'static str {
        match self {
            RunStatus::Complete => "complete",
            RunStatus::Failed => "failed",
            RunStatus::Interrupted => "interrupted",
        }
    }
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFailure {
    /// Time reached \[s\].
    pub t: f64,
    /// The solver's message, or what interrupted the run.
    pub reason: String,
    /// [`RunStatus::Failed`] or [`RunStatus::Interrupted`].
    pub status: RunStatus,
}

/// A transient's output.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// Sample instants \[s\].
    pub time: Vec<f64>,
    /// Sensor channels, model order, each `time.len()` long.
    pub channels: Vec<Vec<f64>>,
    /// Contact events of the gear pairs.
    pub events: Vec<Event>,
    /// Solver work counters.
    pub stats: SolverStats,
    /// Largest |Φ| seen at the samples.
    pub max_constraint_residual: f64,
    /// Wall-clock time \[s\].
    pub wall_time: f64,
    /// Set when the solver failed before the end.
    pub failure: Option<RunFailure>,
}

impl RunOutput {
    /// How the run ended.
    pub fn status(&self) -> RunStatus {
        self.failure
            .as_ref()
            .map_or(RunStatus::Complete, |f| f.status)
    }
    /// Number of impacts of all gear pairs.
    pub fn impacts(&self) -> usize {
        self.events.iter().filter(|e| e.kind == "impact").count()
    }
    /// A channel by position of sensor `name` in `built`.
    pub fn channel<'a>(&'a self, built: &Simulation, name: &str) -> Option<&'a [f64]> {
        let k = built.sensors.iter().position(|s| s.name == name)?;
        Some(&self.channels[k])
    }
}

/// Integrates the load case of `built` from `init` to its duration.
/// `progress(t)` is called after each output sample.
pub fn run_transient(
    built: &mut Simulation,
    init: &InitialValues,
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutput, BuildError> {
    run_until(built, init, built.duration, progress)
}

/// As [`run_transient`], to `t_end` instead of the case's duration.
pub fn run_until(
    built: &mut Simulation,
    init: &InitialValues,
    t_end: f64,
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutput, BuildError> {
    let start = std::time::Instant::now();
    let item = format!("load case `{}`", built.case);
    let mut gen = GenAlpha::new(&built.system, 0.0, &init.q, &init.v, built.integrator).map_err(
        |source| BuildError::Mbd {
            item: item.clone(),
            source,
        },
    )?;
    let rate = built.output_rate.unwrap_or(1000.0);
    check_acquisition(built, rate)?;
    let n_out = ((t_end * rate) - 1e-9).ceil().max(1.0) as usize;
    let ns = built.sensors.len();
    let mut out = RunOutput {
        time: Vec::with_capacity(n_out + 1),
        channels: vec![Vec::with_capacity(n_out + 1); ns],
        events: Vec::new(),
        stats: SolverStats::default(),
        max_constraint_residual: 0.0,
        wall_time: 0.0,
        failure: None,
    };
    let mut vals = vec![0.0; ns];
    let mut phi = vec![0.0; built.system.sizes().n_c];
    let mut states: Vec<ContactState> = Vec::new();
    let mut last_rate: Vec<f64> = Vec::new();
    let mut sample = |built: &Simulation, gen: &GenAlpha, out: &mut RunOutput| {
        let s = gen.state();
        built.read_sensors_into(s.t, s.q, s.v, s.vdot, &mut vals);
        out.time.push(s.t);
        for (c, v) in out.channels.iter_mut().zip(&vals) {
            c.push(*v);
        }
        built.system.constraints_into(s.t, s.q, &mut phi);
        let r = phi.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        out.max_constraint_residual = out.max_constraint_residual.max(r);
        for g in 0..built.gears.len() {
            let o = built.gear_output(g, s.q, s.v);
            if states.len() <= g {
                states.push(o.state);
                last_rate.push(o.x_rate);
                continue;
            }
            let was = states[g];
            if was == ContactState::Lash && o.state != ContactState::Lash {
                out.events.push(Event {
                    t: s.t,
                    kind: "impact",
                    element: built.gears[g].name.clone(),
                    value: last_rate[g].abs(),
                    unit: "m/s",
                    flank: if o.state == ContactState::Drive {
                        "drive"
                    } else {
                        "coast"
                    },
                });
            } else if was != ContactState::Lash && o.state == ContactState::Lash {
                out.events.push(Event {
                    t: s.t,
                    kind: "lash_open",
                    element: built.gears[g].name.clone(),
                    value: 0.0,
                    unit: "m/s",
                    flank: "",
                });
            }
            states[g] = o.state;
            last_rate[g] = o.x_rate;
        }
    };
    sample(built, &gen, &mut out);
    // Progress is reported after each sample and, when samples are far
    // apart in wall time (tiny steps), from inside the integration too.
    let mut last_report = std::time::Instant::now();
    for k in 1..=n_out {
        let t_next = (k as f64 / rate).min(t_end);
        let reached = gen.run_while(&mut built.system, t_next, |st| {
            if last_report.elapsed().as_secs_f64() > PROGRESS_INTERVAL_S {
                progress(st.t);
                last_report = std::time::Instant::now();
            }
            !interrupt_requested()
        });
        match reached {
            Ok(true) => {}
            Ok(false) => {
                // The samples stay on the output grid: the part of the
                // interval since the last one is not kept.
                out.failure = Some(RunFailure {
                    t: gen.state().t,
                    reason: "interrupted by a signal".into(),
                    status: RunStatus::Interrupted,
                });
                break;
            }
            Err(e) => {
                out.failure = Some(RunFailure {
                    t: gen.state().t,
                    reason: e.to_string(),
                    status: RunStatus::Failed,
                });
                break;
            }
        }
        sample(built, &gen, &mut out);
        progress(t_next);
        last_report = std::time::Instant::now();
    }
    acquire(built, &mut out, rate)?;
    out.stats = gen.stats();
    out.wall_time = start.elapsed().as_secs_f64();
    Ok(out)
}

/// The chain of a sensor in the signal crate's plain numbers.
fn chain(a: &clonk_model::model::Acquisition) -> clonk_signal::acquisition::Chain {
    clonk_signal::acquisition::Chain {
        filter: a.filter,
        gain: a.gain,
        offset: a.offset,
        delay: a.delay_s,
    }
}

/// Refuses, before the run, a filter the output rate cannot carry.
fn check_acquisition(built: &Simulation, rate: f64) -> Result<(), BuildError> {
    for s in &built.sensors {
        if let Some((_, fc)) = s.acquisition.as_ref().and_then(|a| a.filter) {
            if fc >= 0.5 * rate {
                return Err(BuildError::Acquisition {
                    sensor: s.name.clone(),
                    reason: format!(
                        "cutoff {fc} Hz is not below half the output rate ({rate} Hz) of load case `{}`; raise `output_rate`",
                        built.case
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Passes each channel with an acquisition chain through it. The samples
/// are on the grid k/rate except a last one at the end time when the
/// duration is not a whole number of periods: the chain then runs on the
/// grid extended by one sample (the ideal signal extrapolated linearly to
/// it) and the acquired value at the end time is interpolated between the
/// two grid samples around it.
fn acquire(built: &Simulation, out: &mut RunOutput, rate: f64) -> Result<(), BuildError> {
    let n = out.time.len();
    let dt = 1.0 / rate;
    let short_end = n >= 3 && {
        let last = out.time[n - 1] - out.time[n - 2];
        (last - dt).abs() > 1e-6 * dt
    };
    for (s, ch) in built.sensors.iter().zip(out.channels.iter_mut()) {
        let Some(a) = &s.acquisition else { continue };
        let c = chain(a);
        let err = |e: clonk_signal::SignalError| BuildError::Acquisition {
            sensor: s.name.clone(),
            reason: e.to_string(),
        };
        if short_end {
            let (t0, t1) = (out.time[n - 2], out.time[n - 1]);
            let (x0, x1) = (ch[n - 2], ch[n - 1]);
            let mut t: Vec<f64> = out.time[..n - 1].to_vec();
            let mut x: Vec<f64> = ch[..n - 1].to_vec();
            t.push(t0 + dt);
            x.push(x0 + (x1 - x0) * dt / (t1 - t0));
            let y = clonk_signal::acquisition::apply(&t, &x, &c).map_err(err)?;
            let w = (t1 - t0) / dt;
            let end = y[n - 2] + w * (y[n - 1] - y[n - 2]);
            ch[..n - 1].copy_from_slice(&y[..n - 1]);
            ch[n - 1] = end;
        } else {
            *ch = clonk_signal::acquisition::apply(&out.time, ch, &c).map_err(err)?;
        }
    }
    Ok(())
}

/// One linearised mode in the model's joint coordinates.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct JointMode {
    /// Damped natural frequency Im s / 2π \[Hz\].
    pub frequency: f64,
    /// Undamped natural frequency |s| / 2π \[Hz\].
    pub natural_frequency: f64,
    /// Damping ratio −Re s / |s|.
    pub damping_ratio: f64,
    /// Shape magnitudes over [`Modes::coordinates`], unit Euclidean norm.
    pub magnitude: Vec<f64>,
    /// Shape phases relative to the largest component \[rad\].
    pub phase: Vec<f64>,
}

/// The linearised modes of a built model.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Modes {
    /// Joint names of the coordinates (single-axis rotational joints).
    pub coordinates: Vec<String>,
    /// Independent coordinates after constraint elimination.
    pub n_dof: usize,
    /// Oscillatory modes (Im s > 0) by frequency; real (overdamped or
    /// rigid-body) roots are left out.
    pub modes: Vec<JointMode>,
}

/// Linearises about the initial state (normally the static equilibrium)
/// and expresses the shapes in the joint coordinates.
pub fn eigen(built: &Simulation, init: &InitialValues) -> Result<Modes, BuildError> {
    let n = built.system.sizes();
    let vdot = vec![0.0; n.n_v];
    let x = DaePoint {
        t: 0.0,
        q: &init.q,
        v: &init.v,
        vdot: &vdot,
        lambda: &init.lambda,
    };
    let lin =
        clonk_mbd::linear::linearize(&built.system, &x).map_err(|source| BuildError::Mbd {
            item: format!("load case `{}`: linearisation", built.case),
            source,
        })?;
    let rows = built.joint_rate_rows(&init.q);
    let coords: Vec<usize> = (0..rows.len()).filter(|&j| rows[j].is_some()).collect();
    let mut modes = Vec::new();
    for m in &lin.modes {
        if m.im <= 1e-9 * m.omega_n.max(1.0) {
            continue;
        }
        let mut z: Vec<(f64, f64)> = coords
            .iter()
            .map(|&j| {
                let r = rows[j].as_ref().unwrap();
                let (mut re, mut im) = (0.0, 0.0);
                for (k, c) in r.iter().enumerate() {
                    re += c * m.shape[k].0;
                    im += c * m.shape[k].1;
                }
                (re, im)
            })
            .collect();
        let norm = z.iter().map(|(a, b)| a * a + b * b).sum::<f64>().sqrt();
        if norm > 0.0 {
            z.iter_mut().for_each(|(a, b)| {
                *a /= norm;
                *b /= norm;
            });
        }
        let kmax = (0..z.len())
            .max_by(|&a, &b| (z[a].0.hypot(z[a].1)).total_cmp(&z[b].0.hypot(z[b].1)))
            .unwrap_or(0);
        let p0 = z.get(kmax).map(|(a, b)| b.atan2(*a)).unwrap_or(0.0);
        modes.push(JointMode {
            frequency: m.im / (2.0 * std::f64::consts::PI),
            natural_frequency: m.omega_n / (2.0 * std::f64::consts::PI),
            damping_ratio: m.zeta,
            magnitude: z.iter().map(|(a, b)| a.hypot(*b)).collect(),
            phase: z
                .iter()
                .map(|(a, b)| {
                    let mut p = b.atan2(*a) - p0;
                    while p > std::f64::consts::PI {
                        p -= 2.0 * std::f64::consts::PI;
                    }
                    while p <= -std::f64::consts::PI {
                        p += 2.0 * std::f64::consts::PI;
                    }
                    p
                })
                .collect(),
        });
    }
    Ok(Modes {
        coordinates: coords
            .iter()
            .map(|&j| built.joints[j].name.clone())
            .collect(),
        n_dof: lin.n_dof,
        modes,
    })
}
