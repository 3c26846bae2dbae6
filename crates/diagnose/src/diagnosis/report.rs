//! What a diagnosis shows: evidence in words, the residual map, and one
//! self-contained HTML page with inline SVG plots (no script, no external
//! resource).

use std::fmt::Write as _;

use super::record::Record;
use super::{MapCell, Report};

/// One channel's curves for the page (decimated).
#[derive(Debug, Clone)]
pub struct Curves {
    pub channel: String,
    pub unit: String,
    pub time: Vec<f64>,
    pub measured: Vec<f64>,
    pub nominal: Vec<f64>,
    pub before: Vec<f64>,
    pub after: Vec<f64>,
    /// The held-out windows (s).
    pub held: Vec<[f64; 2]>,
}

/// Largest number of points drawn per curve.
const MAX_POINTS: usize = 1500;

pub(super) fn curves(
    record: &Record,
    nominal: &[Vec<f64>],
    before: &[Vec<f64>],
    after: &[Vec<f64>],
) -> Vec<Curves> {
    let n = record.time.len();
    let step = n.div_ceil(MAX_POINTS).max(1);
    let pick = |x: &[f64]| x.iter().step_by(step).copied().collect::<Vec<f64>>();
    record
        .channels
        .iter()
        .enumerate()
        .map(|(k, c)| Curves {
            channel: c.name.clone(),
            unit: c.unit.clone(),
            time: pick(&record.time),
            measured: pick(&c.measured),
            nominal: pick(&nominal[k]),
            before: pick(&before[k]),
            after: pick(&after[k]),
            held: record.held_windows.clone(),
        })
        .collect()
}

/// Residual rms in noise units of each channel over `windows` equal time
/// windows.
pub(super) fn residual_map(record: &Record, pred: &[Vec<f64>], windows: usize) -> Vec<MapCell> {
    let n = record.time.len();
    let mut out = Vec::new();
    for (c, p) in record.channels.iter().zip(pred) {
        for w in 0..windows {
            let (a, b) = (
                w * n / windows,
                ((w + 1) * n / windows).max(w * n / windows + 1).min(n),
            );
            let s: f64 = (a..b)
                .map(|i| ((p[i] - c.measured[i]) / c.sigma).powi(2))
                .sum();
            out.push(MapCell {
                channel: c.name.clone(),
                t0: record.time[a],
                t1: record.time[b - 1],
                rms: (s / (b - a) as f64).sqrt(),
            });
        }
    }
    out
}

/// The channel with the largest held-out residual (noise units).
pub(super) fn worst_channel(record: &Record, pred: &[Vec<f64>]) -> String {
    record
        .channels
        .iter()
        .zip(pred)
        .map(|(c, p)| {
            let s: f64 = record
                .held
                .iter()
                .map(|&i| ((p[i] - c.measured[i]) / c.sigma).powi(2))
                .sum();
            (c.name.clone(), s)
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|x| x.0)
        .unwrap_or_default()
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

/// Peaks of |x − mean| after the largest one: (time, value).
fn envelope(t: &[f64], x: &[f64]) -> Vec<(f64, f64)> {
    let m = mean(x);
    let a: Vec<f64> = x.iter().map(|v| (v - m).abs()).collect();
    let imax = (0..a.len())
        .max_by(|&i, &j| a[i].total_cmp(&a[j]))
        .unwrap_or(0);
    (imax.max(1)..a.len().saturating_sub(1))
        .filter(|&i| a[i] > a[i - 1] && a[i] >= a[i + 1])
        .map(|i| (t[i], a[i]))
        .collect()
}

/// Least-squares line `y = a + b t`: (a, b, SSR).
fn line(p: &[(f64, f64)]) -> (f64, f64, f64) {
    let n = p.len() as f64;
    let (st, sy) = p.iter().fold((0.0, 0.0), |s, q| (s.0 + q.0, s.1 + q.1));
    let (mt, my) = (st / n, sy / n);
    let (mut stt, mut sty) = (0.0, 0.0);
    for (t, y) in p {
        stt += (t - mt).powi(2);
        sty += (t - mt) * (y - my);
    }
    let b = if stt > 0.0 { sty / stt } else { 0.0 };
    let a = my - b * mt;
    let ssr = p.iter().map(|(t, y)| (y - a - b * t).powi(2)).sum();
    (a, b, ssr)
}

/// Evidence in words from the recalibrated model's residual: constant
/// bias, gain, lag, and the decay law of each channel's envelope (linear
/// → dry friction, exponential → viscous).
pub(super) fn evidence(record: &Record, pred: &[Vec<f64>]) -> Vec<String> {
    let mut out = Vec::new();
    let dt = 1.0 / record.fs;
    for (c, p) in record.channels.iter().zip(pred) {
        let r: Vec<f64> = p.iter().zip(&c.measured).map(|(a, b)| b - a).collect();
        let n = r.len() as f64;
        let bias = mean(&r);
        let rms = (r.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
        if rms > 1.5 * c.sigma && bias.abs() > 0.8 * rms {
            out.push(format!(
                "`{}`: a constant bias of {bias:.4e} {} ({:.0}% of the residual rms): an offset",
                c.name,
                c.unit,
                100.0 * bias.abs() / rms
            ));
        }
        // Gain and lag of the measured against the predicted channel.
        let (mp, mm) = (mean(p), mean(&c.measured));
        let (mut spp, mut spm) = (0.0, 0.0);
        for (a, b) in p.iter().zip(&c.measured) {
            spp += (a - mp).powi(2);
            spm += (a - mp) * (b - mm);
        }
        if spp > 0.0 && rms > 1.5 * c.sigma {
            let g = spm / spp;
            if (g - 1.0).abs() > 0.02 {
                out.push(format!(
                    "`{}`: the record is {g:.3}× the prediction in least squares",
                    c.name
                ));
            }
            let max_lag = ((0.01 * record.fs) as usize).clamp(1, 200);
            let corr = |lag: usize| -> f64 {
                (lag..p.len())
                    .map(|i| (p[i - lag] - mp) * (c.measured[i] - mm))
                    .sum::<f64>()
            };
            let best = (0..=max_lag)
                .max_by(|&a, &b| corr(a).total_cmp(&corr(b)))
                .unwrap_or(0);
            if best > 0 {
                out.push(format!(
                    "`{}`: the record lags the prediction by {} sample(s) ({:.3e} s) at best correlation",
                    c.name,
                    best,
                    best as f64 * dt
                ));
            }
        }
        // Envelope decay law of the recorded channel after its largest peak.
        let env = envelope(&record.time, &c.measured);
        let env: Vec<(f64, f64)> = env
            .into_iter()
            .filter(|(_, a)| *a > 5.0 * c.sigma)
            .collect();
        if env.len() >= 6 {
            let (_, b_lin, ssr_lin) = line(&env);
            let logs: Vec<(f64, f64)> = env.iter().map(|(t, a)| (*t, a.ln())).collect();
            let (a_exp, b_exp, _) = line(&logs);
            let ssr_exp: f64 = env
                .iter()
                .map(|(t, a)| (a - (a_exp + b_exp * t).exp()).powi(2))
                .sum();
            if b_lin < 0.0 {
                let law = if ssr_lin < 0.5 * ssr_exp {
                    "linear (as dry friction gives)"
                } else if ssr_exp < 0.5 * ssr_lin {
                    "exponential (as viscous damping gives)"
                } else {
                    "between linear and exponential"
                };
                out.push(format!(
                    "`{}`: the envelope of the recorded decay is {law} over {} peaks (SSR linear {ssr_lin:.3e}, exponential {ssr_exp:.3e})",
                    c.name,
                    env.len()
                ));
            }
        }
    }
    out
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn finite_range(xs: &[&[f64]]) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for x in xs {
        for v in x.iter().filter(|v| v.is_finite()) {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    if hi - lo <= 1e-300 * (1.0 + lo.abs()) {
        return (lo - 1.0, hi + 1.0);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn polyline(
    t: &[f64],
    y: &[f64],
    map: &dyn Fn(f64, f64) -> (f64, f64),
    colour: &str,
    width: f64,
) -> String {
    let mut pts = String::new();
    for (a, b) in t.iter().zip(y) {
        if b.is_finite() {
            let (x, y) = map(*a, *b);
            let _ = write!(pts, "{x:.1},{y:.1} ");
        }
    }
    format!(
        "<polyline fill=\"none\" stroke=\"{colour}\" stroke-width=\"{width}\" points=\"{pts}\"/>"
    )
}

fn svg_channel(c: &Curves) -> String {
    let (w, h, l, r, tp, b) = (860.0, 260.0, 70.0, 10.0, 20.0, 30.0);
    let t0 = c.time.first().copied().unwrap_or(0.0);
    let t1 = c.time.last().copied().unwrap_or(1.0).max(t0 + 1e-12);
    let (y0, y1) = finite_range(&[&c.measured, &c.before, &c.after]);
    let map = move |t: f64, y: f64| {
        (
            l + (t - t0) / (t1 - t0) * (w - l - r),
            tp + (1.0 - (y - y0) / (y1 - y0)) * (h - tp - b),
        )
    };
    let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" role=\"img\" aria-label=\"{}\">", esc(&c.channel));
    let _ = write!(
        s,
        "<rect x=\"{l}\" y=\"{tp}\" width=\"{}\" height=\"{}\" fill=\"#fafafa\" stroke=\"#999\"/>",
        w - l - r,
        h - tp - b
    );
    for [a, z] in &c.held {
        let (xa, _) = map(*a, y0);
        let (xz, _) = map(*z, y0);
        let _ = write!(
            s,
            "<rect x=\"{xa:.1}\" y=\"{tp}\" width=\"{:.1}\" height=\"{}\" fill=\"#eef3ff\"/>",
            (xz - xa).max(0.0),
            h - tp - b
        );
    }
    s.push_str(&polyline(&c.time, &c.measured, &map, "#222", 1.2));
    s.push_str(&polyline(&c.time, &c.before, &map, "#d62728", 1.0));
    s.push_str(&polyline(&c.time, &c.after, &map, "#2ca02c", 1.0));
    for k in 0..=4 {
        let f = k as f64 / 4.0;
        let (x, _) = map(t0 + f * (t1 - t0), y0);
        let (_, y) = map(t0, y0 + f * (y1 - y0));
        let _ = write!(
            s,
            "<text x=\"{x:.1}\" y=\"{}\" font-size=\"11\" text-anchor=\"middle\">{:.3}</text>",
            h - 10.0,
            t0 + f * (t1 - t0)
        );
        let _ = write!(
            s,
            "<text x=\"{}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"end\">{:.3e}</text>",
            l - 4.0,
            y + 4.0,
            y0 + f * (y1 - y0)
        );
    }
    let _ = write!(s, "<text x=\"{}\" y=\"14\" font-size=\"12\">{} [{}] — black: recording, red: recalibrated model, green: with the diagnosed effects; shaded: held out; time in s</text>", l, esc(&c.channel), esc(&c.unit));
    s.push_str("</svg>");
    s
}

fn svg_map(map: &[MapCell]) -> String {
    let mut channels: Vec<&str> = Vec::new();
    for c in map {
        if !channels.contains(&c.channel.as_str()) {
            channels.push(&c.channel);
        }
    }
    let per = map.len() / channels.len().max(1);
    let (cw, ch, l) = (40.0, 22.0, 260.0);
    let w = l + cw * per as f64 + 10.0;
    let h = ch * channels.len() as f64 + 30.0;
    let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" role=\"img\" aria-label=\"residual map\">");
    for (k, name) in channels.iter().enumerate() {
        let y = 10.0 + k as f64 * ch;
        let _ = write!(
            s,
            "<text x=\"{}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"end\">{}</text>",
            l - 6.0,
            y + 15.0,
            esc(name)
        );
        for (j, cell) in map.iter().filter(|c| c.channel == *name).enumerate() {
            // 1× noise white, 10× and above full red.
            let f = ((cell.rms.max(1.0)).log10()).clamp(0.0, 1.0);
            let g = (255.0 * (1.0 - f)) as u8;
            let _ = write!(s, "<rect x=\"{:.1}\" y=\"{y:.1}\" width=\"{cw}\" height=\"{ch}\" fill=\"rgb(255,{g},{g})\" stroke=\"#ccc\"><title>{:.3}-{:.3} s: {:.2}× noise</title></rect>", l + j as f64 * cw, cell.t0, cell.t1, cell.rms);
        }
    }
    let _ = write!(s, "<text x=\"{l}\" y=\"{:.1}\" font-size=\"11\">time windows left to right; white = at noise, red = 10× noise or more</text>", h - 6.0);
    s.push_str("</svg>");
    s
}

/// The report page: verdict, figures, evidence, candidates, overlays and
/// the residual map.
pub fn html(report: &Report, curves: &[Curves]) -> String {
    let mut s = String::from("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>clonk diagnose</title><style>body{font-family:sans-serif;max-width:920px;margin:1em auto;color:#222}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;font-size:13px}th{background:#f0f0f0}.v{font-size:18px;font-weight:bold}</style></head><body>\n");
    let _ = write!(
        s,
        "<h1>Diagnosis of {} (case {})</h1><p>Recording: {}</p>",
        esc(&report.model),
        esc(&report.case),
        esc(&report.recording)
    );
    s.push_str("<h2>Verdict</h2><ul>");
    for f in &report.verdict {
        let params: Vec<String> = f
            .parameters
            .iter()
            .map(|(k, v)| {
                let sd = f.uncertainty.get(k).copied().unwrap_or(f64::NAN);
                format!("{} = {v:.4e} ± {sd:.1e}", esc(k))
            })
            .collect();
        let _ = write!(
            s,
            "<li><span class=\"v\">{}</span> {} {}<br><small>{}</small></li>",
            esc(&f.physics),
            if f.location.is_empty() {
                String::new()
            } else {
                format!("at <b>{}</b>", esc(&f.location))
            },
            params.join(", "),
            esc(&f.note)
        );
    }
    s.push_str("</ul>");
    let _ = write!(s, "<p>Held-out NRMSE: nominal {:.4}, recalibrated {:.4}, with the diagnosed effects {:.4} (residual {:.2}× → {:.2}× the noise). Compared over {:.3}–{:.3} s; held out: {}; {} model runs.</p>", report.nrmse_nominal, report.nrmse_before, report.nrmse_after, report.noise_ratio_before, report.noise_ratio_after, report.span[0], report.span[1], report.held_out_windows.iter().map(|w| format!("{:.3}–{:.3} s", w[0], w[1])).collect::<Vec<_>>().join(", "), report.model_runs);
    s.push_str("<h2>Evidence</h2><ul>");
    for e in &report.evidence {
        let _ = write!(s, "<li>{}</li>", esc(e));
    }
    if report.evidence.is_empty() {
        s.push_str("<li>no bias, gain, lag or decay law stands out</li>");
    }
    s.push_str("</ul><h2>Channels</h2>");
    for c in curves {
        s.push_str(&svg_channel(c));
    }
    s.push_str("<h2>Residual of the recalibrated model (noise units)</h2>");
    s.push_str(&svg_map(&report.residual_map));
    s.push_str("<h2>Candidates</h2><table><tr><th>physics</th><th>location</th><th>sensitivity</th><th>score</th><th>ΔBIC (held out)</th><th>held-out rms / noise</th><th>accepted</th></tr>");
    for c in &report.candidates {
        let _ = write!(s, "<tr><td>{}</td><td>{}</td><td>{:.2}</td><td>{:.3}</td><td>{}</td><td>{}</td><td>{}</td></tr>", esc(&c.physics), esc(&c.location), c.sensitivity, c.score, c.delta_bic.map_or("–".into(), |x| format!("{x:.1}")), c.held_out_rms.map_or("–".into(), |x| format!("{x:.2}")), if c.accepted { "yes" } else { "" });
    }
    s.push_str("</table><h2>Recalibration</h2><table><tr><th>parameter</th><th>nominal</th><th>recalibrated</th><th>σ</th></tr>");
    for r in &report.recalibration {
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{:.5e}</td><td>{:.5e}</td><td>{:.1e}</td></tr>",
            esc(&r.name),
            r.nominal,
            r.value,
            r.sigma
        );
    }
    s.push_str("</table>");
    if !report.ignored_channels.is_empty() {
        let _ = write!(
            s,
            "<p>Recording channels that name no sensor (ignored): {}</p>",
            esc(&report.ignored_channels.join(", "))
        );
    }
    if !report.unrecorded_sensors.is_empty() {
        let _ = write!(
            s,
            "<p>Model sensors not in the recording: {}</p>",
            esc(&report.unrecorded_sensors.join(", "))
        );
    }
    s.push_str("</body></html>\n");
    s
}
