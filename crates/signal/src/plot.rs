//! PNG plots of time histories and spectra with `plotters`.
//!
//! Text is drawn by `ab_glyph` with DejaVu Sans embedded in the binary (the
//! `dejavu` crate), so plots render the same on a machine without system
//! fonts or fontconfig. The PNG is drawn to a temporary file beside the
//! target and renamed into place.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

use crate::error::{Result, SignalError};
use crate::recording::Recording;

const FONT: &str = "sans-serif";

/// Colours of successive series (Okabe–Ito, distinguishable in colour-blind
/// vision).
const COLOURS: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

fn register_font() -> std::result::Result<(), String> {
    static DONE: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .map_err(|_| "embedded DejaVu Sans font rejected".to_string())?;
        plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold())
            .map_err(|_| "embedded DejaVu Sans Bold font rejected".to_string())
    })
    .clone()
}

/// One line of a plot.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    pub label: &'a str,
    pub x: &'a [f64],
    pub y: &'a [f64],
}

/// Axes and size of a plot. Labels should carry units, e.g. `"time [s]"`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotSpec {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub width: u32,
    pub height: u32,
}

impl PlotSpec {
    /// Linear axes, 1200 × 700 pixels.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            log_x: false,
            log_y: false,
            width: 1200,
            height: 700,
        }
    }
}

fn plot_err(file: &Path, reason: impl std::fmt::Display) -> SignalError {
    SignalError::Plot {
        file: file.to_path_buf(),
        reason: reason.to_string(),
    }
}

/// Largest magnitude an axis end may take: spans up to 2·AXIS_LIMIT and
/// their 5 % pads stay finite, so that plotters' tick arithmetic never sees
/// an infinite or NaN range (a channel at ±1e308 would otherwise give
/// `hi - lo = inf`).
const AXIS_LIMIT: f64 = f64::MAX / 8.0;

/// Most decades a log axis spans (below its top).
const LOG_DECADES: i32 = 200;

/// Axis range over finite values (positive ones on a log axis), padded by
/// 5 % on linear axes. The ends are clamped to ±[`AXIS_LIMIT`] (log: to
/// [f64::MIN_POSITIVE, AXIS_LIMIT], at most [`LOG_DECADES`] decades) and a range that is empty, or narrower
/// than the rounding of its ends, is widened, so that the result is always
/// a finite span `lo < hi`.
fn range(values: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        return None;
    }
    if log {
        let (lo, hi) = (
            lo.clamp(f64::MIN_POSITIVE, AXIS_LIMIT),
            hi.clamp(f64::MIN_POSITIVE, AXIS_LIMIT),
        );
        let (lo, hi) = if hi / lo < 10.0 {
            (lo / 2.0, hi * 2.0)
        } else {
            (lo, hi)
        };
        // At most LOG_DECADES decades below the top: plotters' log axis
        // works with hi / lo, which overflows to inf past ~308 decades
        // (measured: 1e-1..1e308 never returned).
        let (lo, hi) = (lo.max(f64::MIN_POSITIVE), hi.min(2.0 * AXIS_LIMIT));
        return Some((lo.max(hi * 10f64.powi(-LOG_DECADES)), hi));
    }
    let (lo, hi) = (
        lo.clamp(-AXIS_LIMIT, AXIS_LIMIT),
        hi.clamp(-AXIS_LIMIT, AXIS_LIMIT),
    );
    // All equal, or equal to within the rounding of the ends: half the
    // magnitude (at least 1) either side.
    let pad = if hi - lo > 1e-12 * lo.abs().max(hi.abs()) {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    Some((lo - pad, hi + pad))
}

fn temp_png(path: &Path) -> Result<clonk_h5::TempFile> {
    Ok(clonk_h5::TempFile::beside(path)?)
}

fn finish(
    tmp: clonk_h5::TempFile,
    path: &Path,
    drawn: std::result::Result<(), String>,
) -> Result<()> {
    // An uncommitted temporary file is removed when dropped.
    drawn.map_err(|e| plot_err(path, e))?;
    Ok(tmp.commit()?)
}

/// Tick label: up to four significant digits, no trailing zeros,
/// exponent form outside [1e-3, 1e5).
fn tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        return "0".into();
    }
    let trim = |s: String| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        trim(format!("{v:.decimals$}"))
    } else {
        let s = format!("{v:.2e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        format!("{}e{e}", trim(m.to_string()))
    }
}

/// Reduce a dense series to its min/max envelope over about two buckets
/// per pixel column, in index order (samples are ordered in x), so that
/// thousands of samples per pixel draw as a solid band and not as broken
/// sub-pixel segments.
fn envelope(points: Vec<(f64, f64)>, columns: usize) -> Vec<(f64, f64)> {
    let buckets = 2 * columns.max(1);
    if points.len() <= 2 * buckets {
        return points;
    }
    let per = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for chunk in points.chunks(per) {
        let (mut lo, mut hi) = (chunk[0], chunk[0]);
        let (mut ilo, mut ihi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < lo.1 {
                lo = *p;
                ilo = i;
            }
            if p.1 > hi.1 {
                hi = *p;
                ihi = i;
            }
        }
        if ilo <= ihi {
            out.push(lo);
            out.push(hi);
        } else {
            out.push(hi);
            out.push(lo);
        }
    }
    out
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

#[allow(clippy::too_many_arguments)]
fn draw_chart<X, Y>(
    area: &Area<'_>,
    title: &str,
    x_label: &str,
    y_label: &str,
    x_spec: X,
    y_spec: Y,
    series: &[Series<'_>],
    keep: impl Fn(f64, f64) -> bool,
    caption_size: u32,
) -> std::result::Result<(), String>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, caption_size))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d(x_spec, y_spec)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((FONT, 15))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .axis_desc_style((FONT, 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    let columns = area.dim_in_pixel().0 as usize;
    for (i, s) in series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let points: Vec<(f64, f64)> =
            s.x.iter()
                .zip(s.y)
                .map(|(&x, &y)| (x, y))
                .filter(|&(x, y)| keep(x, y))
                .collect();
        // Thick strokes are polygons with mitred joins, which spike on the
        // zig-zag of an envelope: dense series are drawn one pixel wide.
        let dense = points.len() > 4 * columns;
        let points = envelope(points, columns);
        let width = if dense { 1 } else { 2 };
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(width)))
            .map_err(|e| e.to_string())?
            .label(s.label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
            });
    }
    if series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn draw_any(
    area: &Area<'_>,
    spec: &PlotSpec,
    series: &[Series<'_>],
    caption_size: u32,
) -> std::result::Result<(), String> {
    for s in series {
        if s.x.len() != s.y.len() {
            return Err(format!(
                "series {:?}: {} x values, {} y values",
                s.label,
                s.x.len(),
                s.y.len()
            ));
        }
    }
    let keep = |x: f64, y: f64| {
        x.is_finite() && y.is_finite() && (!spec.log_x || x > 0.0) && (!spec.log_y || y > 0.0)
    };
    let xs = series.iter().flat_map(|s| {
        s.x.iter()
            .zip(s.y)
            .filter(|(&x, &y)| keep(x, y))
            .map(|(&x, _)| x)
    });
    let (x0, x1) = range(xs, spec.log_x).ok_or("no finite points to plot")?;
    let ys = series.iter().flat_map(|s| {
        s.x.iter()
            .zip(s.y)
            .filter(|(&x, &y)| keep(x, y))
            .map(|(_, &y)| y)
    });
    let (y0, y1) = range(ys, spec.log_y).ok_or("no finite points to plot")?;
    let (t, xl, yl) = (&spec.title, &spec.x_label, &spec.y_label);
    match (spec.log_x, spec.log_y) {
        (false, false) => draw_chart(area, t, xl, yl, x0..x1, y0..y1, series, keep, caption_size),
        (true, false) => draw_chart(
            area,
            t,
            xl,
            yl,
            (x0..x1).log_scale(),
            y0..y1,
            series,
            keep,
            caption_size,
        ),
        (false, true) => draw_chart(
            area,
            t,
            xl,
            yl,
            x0..x1,
            (y0..y1).log_scale(),
            series,
            keep,
            caption_size,
        ),
        (true, true) => draw_chart(
            area,
            t,
            xl,
            yl,
            (x0..x1).log_scale(),
            (y0..y1).log_scale(),
            series,
            keep,
            caption_size,
        ),
    }
}

/// Draw several series on one pair of axes into the PNG at `path`.
pub fn line_plot_png(path: &Path, spec: &PlotSpec, series: &[Series<'_>]) -> Result<()> {
    register_font().map_err(|e| plot_err(path, e))?;
    if series.is_empty() {
        return Err(plot_err(path, "nothing to plot"));
    }
    let tmp = temp_png(path)?;
    let drawn = (|| {
        let root = BitMapBackend::new(tmp.path(), (spec.width, spec.height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        draw_any(&root, spec, series, 24)?;
        root.present().map_err(|e| e.to_string())
    })();
    finish(tmp, path, drawn)
}

/// Time histories of the named channels of a recording, one panel per
/// channel stacked vertically, each with its own unit on the y axis.
pub fn time_history_png(
    path: &Path,
    rec: &Recording,
    channels: &[&str],
    title: &str,
) -> Result<()> {
    register_font().map_err(|e| plot_err(path, e))?;
    if channels.is_empty() {
        return Err(plot_err(path, "no channels to plot"));
    }
    let chans = channels
        .iter()
        .map(|&n| rec.channel(n))
        .collect::<Result<Vec<_>>>()?;
    let tmp = temp_png(path)?;
    let height = (260 * chans.len() as u32).max(400) + 40;
    let drawn = (|| {
        let root = BitMapBackend::new(tmp.path(), (1200, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root.titled(title, (FONT, 24)).map_err(|e| e.to_string())?;
        let panels = root.split_evenly((chans.len(), 1));
        for (panel, c) in panels.iter().zip(&chans) {
            let spec = PlotSpec::new(&c.name, "time [s]", &format!("{} [{}]", c.name, c.unit));
            let s = Series {
                label: "",
                x: &rec.time,
                y: &c.values,
            };
            draw_any(panel, &spec, &[s], 18)?;
        }
        root.present().map_err(|e| e.to_string())
    })();
    finish(tmp, path, drawn)
}

/// Memory layout of a grid of values over `x` (e.g. time) and `y` (e.g.
/// frequency).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GridLayout {
    /// `values[ix * y.len() + iy]`, as a [`crate::spectrum::Spectrogram`]
    /// (frames × bins).
    XMajor,
    /// `values[iy * x.len() + ix]`, as [`crate::cwt::MorletCwt`] output
    /// (frequencies × samples).
    YMajor,
}

/// Colour scale of a heat map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeatScale {
    /// Values as they are.
    Linear,
    /// `10 log10(v / max)` for powers (PSD) or `20 log10(v / max)` for
    /// amplitudes, clipped `range_db` below the maximum.
    Decibel { power: bool, range_db: f64 },
}

/// A grid of values to draw as a heat map.
#[derive(Debug, Clone, Copy)]
pub struct Grid<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub values: &'a [f64],
    pub layout: GridLayout,
}

/// Perceptually ordered colour map (anchors of viridis), `t` in [0, 1].
fn colour_map(t: f64) -> RGBColor {
    const ANCHORS: [(f64, f64, f64); 6] = [
        (68.0, 1.0, 84.0),
        (65.0, 68.0, 135.0),
        (42.0, 120.0, 142.0),
        (34.0, 168.0, 132.0),
        (122.0, 209.0, 81.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (ANCHORS.len() - 1) as f64;
    let i = (s.floor() as usize).min(ANCHORS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (ANCHORS[i], ANCHORS[i + 1]);
    let mix = |p: f64, q: f64| (p + f * (q - p)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Cell edges of `n` display cells over source centres `c`: midpoints,
/// with half a cell beyond the first and last centre (geometric on a log
/// axis).
fn edges(c: &[f64], log: bool) -> Vec<f64> {
    let n = c.len();
    let mid = |a: f64, b: f64| if log { (a * b).sqrt() } else { 0.5 * (a + b) };
    let mut e = Vec::with_capacity(n + 1);
    if n == 1 {
        let h = if log { c[0] * 0.5 } else { 0.5 };
        return vec![c[0] - h, c[0] + h];
    }
    let first = if log {
        c[0] * c[0] / c[1]
    } else {
        2.0 * c[0] - c[1]
    };
    let last = if log {
        c[n - 1] * c[n - 1] / c[n - 2]
    } else {
        2.0 * c[n - 1] - c[n - 2]
    };
    e.push(mid(first, c[0]));
    for w in c.windows(2) {
        e.push(mid(w[0], w[1]));
    }
    e.push(mid(c[n - 1], last));
    e
}

/// Heat map (spectrogram, scalogram) with a colour bar. `spec.log_y` puts
/// the y axis (frequency) on a log scale; rows at y ≤ 0 are then dropped.
/// Grids larger than the plot are max-pooled (a short transient stays
/// visible).
pub fn heatmap_png(
    path: &Path,
    spec: &PlotSpec,
    grid: &Grid<'_>,
    scale: HeatScale,
    bar_label: &str,
) -> Result<()> {
    register_font().map_err(|e| plot_err(path, e))?;
    let (nx, ny) = (grid.x.len(), grid.y.len());
    if nx == 0 || ny == 0 || grid.values.len() != nx * ny {
        return Err(plot_err(
            path,
            format!("grid of {nx} × {ny} with {} values", grid.values.len()),
        ));
    }
    let at = |ix: usize, iy: usize| match grid.layout {
        GridLayout::XMajor => grid.values[ix * ny + iy],
        GridLayout::YMajor => grid.values[iy * nx + ix],
    };
    let rows: Vec<usize> = (0..ny)
        .filter(|&i| !spec.log_y || grid.y[i] > 0.0)
        .collect();
    if rows.is_empty() {
        return Err(plot_err(path, "no positive y values for a log axis"));
    }
    // Display cells: at most 600 × 300, each the max of its source cells.
    let dx = nx.min(600);
    let dy = rows.len().min(300);
    let split = |n: usize, d: usize| -> Vec<(usize, usize)> {
        (0..d)
            .map(|k| (k * n / d, ((k + 1) * n / d).max(k * n / d + 1)))
            .collect()
    };
    let xs = split(nx, dx);
    let ys = split(rows.len(), dy);
    let mut cells = vec![f64::NEG_INFINITY; dx * dy];
    for (i, &(x0, x1)) in xs.iter().enumerate() {
        for (j, &(y0, y1)) in ys.iter().enumerate() {
            let mut m = f64::NEG_INFINITY;
            for ix in x0..x1 {
                for &iy in &rows[y0..y1] {
                    let v = at(ix, iy);
                    if v.is_finite() && v > m {
                        m = v;
                    }
                }
            }
            cells[i * dy + j] = m;
        }
    }
    let max = cells.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if !max.is_finite() {
        return Err(plot_err(path, "no finite values to plot"));
    }
    let (lo, hi, mapped): (f64, f64, Vec<f64>) = match scale {
        HeatScale::Linear => {
            let min = cells
                .iter()
                .cloned()
                .filter(|v| v.is_finite())
                .fold(f64::INFINITY, f64::min);
            // Finite colour-bar span even for ±1e308 or all-equal cells.
            let (lo, hi) = (
                min.clamp(-AXIS_LIMIT, AXIS_LIMIT),
                max.clamp(-AXIS_LIMIT, AXIS_LIMIT),
            );
            let hi = if hi - lo > 1e-12 * lo.abs().max(hi.abs()) {
                hi
            } else {
                lo + lo.abs().max(1.0)
            };
            (lo, hi, cells.clone())
        }
        HeatScale::Decibel { power, range_db } => {
            if max <= 0.0 || range_db.is_nan() || range_db <= 0.0 {
                return Err(plot_err(
                    path,
                    "decibel scale needs positive values and range",
                ));
            }
            let k = if power { 10.0 } else { 20.0 };
            let m = cells
                .iter()
                .map(|&v| {
                    if v > 0.0 {
                        (k * (v / max).log10()).max(-range_db)
                    } else {
                        -range_db
                    }
                })
                .collect();
            (-range_db, 0.0, m)
        }
    };
    // Centres of the display cells, and their edges.
    let cx: Vec<f64> = xs
        .iter()
        .map(|&(a, b)| 0.5 * (grid.x[a] + grid.x[b - 1]))
        .collect();
    let cy: Vec<f64> = ys
        .iter()
        .map(|&(a, b)| {
            let (p, q) = (grid.y[rows[a]], grid.y[rows[b - 1]]);
            if spec.log_y {
                (p * q).sqrt()
            } else {
                0.5 * (p + q)
            }
        })
        .collect();
    let ex = edges(&cx, false);
    let ey = edges(&cy, spec.log_y);
    let tmp = temp_png(path)?;
    let drawn = (|| {
        let root = BitMapBackend::new(tmp.path(), (spec.width, spec.height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (main, bar) = root.split_horizontally(spec.width.saturating_sub(130));
        let x_range = ex[0]..ex[ex.len() - 1];
        let y_range = ey[0]..ey[ey.len() - 1];
        let rects = (0..dx)
            .flat_map(|i| (0..dy).map(move |j| (i, j)))
            .map(|(i, j)| {
                let t = (mapped[i * dy + j] - lo) / (hi - lo);
                Rectangle::new(
                    [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])],
                    colour_map(t).filled(),
                )
            });
        if spec.log_y {
            let mut chart = ChartBuilder::on(&main)
                .caption(&spec.title, (FONT, 24))
                .margin(12)
                .x_label_area_size(48)
                .y_label_area_size(80)
                .build_cartesian_2d(x_range, y_range.log_scale())
                .map_err(|e| e.to_string())?;
            chart.draw_series(rects).map_err(|e| e.to_string())?;
            mesh(&mut chart, spec)?;
        } else {
            let mut chart = ChartBuilder::on(&main)
                .caption(&spec.title, (FONT, 24))
                .margin(12)
                .x_label_area_size(48)
                .y_label_area_size(80)
                .build_cartesian_2d(x_range, y_range)
                .map_err(|e| e.to_string())?;
            chart.draw_series(rects).map_err(|e| e.to_string())?;
            mesh(&mut chart, spec)?;
        }
        // Colour bar.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(50)
            .margin_bottom(60)
            .margin_right(12)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(|e| e.to_string())?;
        let steps = 128;
        cb.draw_series((0..steps).map(|k| {
            let a = lo + (hi - lo) * k as f64 / steps as f64;
            let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                colour_map((k as f64 + 0.5) / steps as f64).filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
        cb.configure_mesh()
            .disable_x_mesh()
            .disable_x_axis()
            .disable_y_mesh()
            .y_desc(bar_label)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
            .y_label_formatter(&|v| tick(*v))
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())
    })();
    finish(tmp, path, drawn)
}

fn mesh<X, Y>(
    chart: &mut ChartContext<'_, BitMapBackend<'_>, Cartesian2d<X, Y>>,
    spec: &PlotSpec,
) -> std::result::Result<(), String>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&spec.x_label)
        .y_desc(&spec.y_label)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()
        .map_err(|e| e.to_string())
}
