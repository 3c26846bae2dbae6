//! PNG plots render, with text, without system fonts.

use std::path::{Path, PathBuf};

use clonk_signal::cwt::{log_frequencies, MorletCwt, OMEGA0};
use clonk_signal::plot::{
    heatmap_png, line_plot_png, time_history_png, Grid, GridLayout, HeatScale, PlotSpec, Series,
};
use clonk_signal::recording::{CsvOptions, Recording};
use clonk_signal::spectrum::{stft, SpectrogramScaling, StftConfig, Window};
use clonk_signal::spectrum::{welch_psd, WelchConfig};

/// Keep a copy of a plot in CLONK_PLOT_DIR, when set, for looking at.
fn keep(path: &Path) {
    if let Some(dir) = std::env::var_os("CLONK_PLOT_DIR") {
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::copy(path, Path::new(&dir).join(path.file_name().unwrap())).unwrap();
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("clonk_signal_plot_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Decode an RGB(A) PNG: (width, height, pixels as RGB triples).
fn decode(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let step = info.color_type.samples();
    let px = buf[..info.buffer_size()]
        .chunks(step)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, px)
}

/// Count of near-black pixels (text, axes, legend frame) in rows y0..y1.
fn dark(px: &[[u8; 3]], width: u32, y0: u32, y1: u32) -> usize {
    (y0..y1)
        .flat_map(|y| (0..width).map(move |x| (y * width + x) as usize))
        .filter(|&i| px[i].iter().all(|&c| c < 90))
        .count()
}

// Reference: the PNG specification (ISO/IEC 15948, IHDR carries width and
// height) and the layout of the plot: the title band (top 40 px) holds
// nothing but the caption, so dark pixels there are glyphs from the
// embedded font — a plot without a usable font would have none (the
// caption is the only thing drawn there). The series colour (Okabe–Ito
// blue 0,114,178) must appear in the plot area. Counts are thresholds,
// not exact values: at least 200 dark pixels (a 24 px caption of 30
// characters has thousands) and 500 blue ones.
#[test]
fn spectrum_plot_with_log_frequency_has_text_and_lines() {
    let dir = scratch("psd");
    let fs = 1000.0;
    let x: Vec<f64> = (0..8192)
        .map(|i| {
            let t = i as f64 / fs;
            (2.0 * std::f64::consts::PI * 50.0 * t).sin()
                + 0.1 * (2.0 * std::f64::consts::PI * 210.0 * t).sin()
        })
        .collect();
    let psd = welch_psd(&x, fs, &WelchConfig::hann(1024)).unwrap();
    let mut spec = PlotSpec::new(
        "Welch PSD of a two-tone test signal",
        "frequency [Hz]",
        "PSD [N² m²/Hz]",
    );
    spec.log_x = true;
    spec.log_y = true;
    let path = dir.join("psd.png");
    line_plot_png(
        &path,
        &spec,
        &[Series {
            label: "torque",
            x: &psd.freq,
            y: &psd.psd,
        }],
    )
    .unwrap();
    keep(&path);
    let (w, h, px) = decode(&path);
    assert_eq!((w, h), (1200, 700));
    let title = dark(&px, w, 0, 40);
    let blue = px.iter().filter(|p| **p == [0, 114, 178]).count();
    println!("title dark pixels {title}, series pixels {blue}");
    assert!(title > 200, "no caption glyphs: {title}");
    assert!(blue > 500, "no series drawn: {blue}");
    // Nothing to plot is an error naming the file, not a panic.
    let e = line_plot_png(
        &dir.join("empty.png"),
        &spec,
        &[Series {
            label: "x",
            x: &[0.0],
            y: &[-1.0],
        }],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("empty.png") && e.contains("no finite points"),
        "{e}"
    );
    assert!(!dir.join("empty.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

// Reference: as above, for the stacked time-history plot: one panel per
// channel (height 260 px per panel + 40 px title), each panel drawing its
// series in the first colour.
#[test]
fn time_history_panels() {
    let dir = scratch("th");
    let text: String = std::iter::once("time_s,torque_Nm,speed [rpm]\n".to_string())
        .chain((0..500).map(|i| {
            let t = i as f64 * 1e-3;
            format!(
                "{t},{},{}\n",
                (40.0 * t).sin() * 100.0,
                1500.0 + 300.0 * (7.0 * t).cos()
            )
        }))
        .collect();
    let rec = Recording::from_csv_str(&text, Path::new("th.csv"), &CsvOptions::default()).unwrap();
    let path = dir.join("th.png");
    time_history_png(&path, &rec, &["torque", "speed"], "Bench run").unwrap();
    keep(&path);
    let (w, h, px) = decode(&path);
    assert_eq!((w, h), (1200, 2 * 260 + 40));
    let blue_top = (0..h / 2)
        .flat_map(|y| (0..w).map(move |x| (y * w + x) as usize))
        .filter(|&i| px[i] == [0, 114, 178])
        .count();
    let blue_bottom = (h / 2..h)
        .flat_map(|y| (0..w).map(move |x| (y * w + x) as usize))
        .filter(|&i| px[i] == [0, 114, 178])
        .count();
    assert!(
        blue_top > 300 && blue_bottom > 300,
        "{blue_top} {blue_bottom}"
    );
    assert!(dark(&px, w, 0, 36) > 100);
    // Regression (mitre spikes): a dense zig-zag of 60 000 samples drawn
    // with thick strokes spiked far outside its panel. The series must stay
    // inside the plot area: no series pixel in the title band.
    let dense: String = std::iter::once("time_s,x_N\n".to_string())
        .chain((0..60_000).map(|i| {
            format!(
                "{},{}\n",
                i as f64 * 1e-4,
                if i % 3 == 0 {
                    1.0
                } else {
                    -1.0 + (i % 7) as f64 * 0.01
                }
            )
        }))
        .collect();
    let rec_dense =
        Recording::from_csv_str(&dense, Path::new("dense.csv"), &CsvOptions::default()).unwrap();
    let path_dense = dir.join("dense.png");
    time_history_png(&path_dense, &rec_dense, &["x"], "Dense").unwrap();
    let (w, _, px) = decode(&path_dense);
    let leaked = (0..60)
        .flat_map(|y| (0..w).map(move |x| (y * w + x) as usize))
        .filter(|&i| px[i] == [0, 114, 178])
        .count();
    assert_eq!(leaked, 0, "series pixels above the plot area");
    let e = time_history_png(&path, &rec, &["nope"], "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("no channel \"nope\""), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn column_of(px: &[[u8; 3]], w: u32, h: u32, colour: [u8; 3]) -> Vec<u32> {
    let mut cols: Vec<u32> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| px[(y * w + x) as usize] == colour)
        .map(|(x, _)| x)
        .collect();
    cols.sort_unstable();
    cols.dedup();
    cols
}

// Reference: the heat-map layout and the colour map's end points. A 100 Hz
// tone of amplitude 1 with one impulse ("clonk") of height 40 at t = 1.0 s:
// in the amplitude spectrogram (dB, 60 dB range) the maximum — the top
// colour of the map, (253, 231, 37) — lies in the frames that contain the
// impulse, so its pixels sit in a narrow band of columns around t = 1 s,
// i.e. the middle of the 2 s time axis (the plot area spans about
// x = 92…1058 px: 1 s is near 575 px; tolerance ±60 px, two frame widths).
// The bottom colour (68, 1, 84) is present (clipped cells). A CWT
// scalogram on a log frequency axis renders too.
#[test]
fn spectrogram_and_scalogram_heat_maps() {
    let dir = scratch("heat");
    let fs = 2000.0;
    let n = 4000;
    let mut x: Vec<f64> = (0..n)
        .map(|i| (2.0 * std::f64::consts::PI * 100.0 * i as f64 / fs).sin())
        .collect();
    x[2000] += 40.0;
    let sg = stft(
        &x,
        fs,
        &StftConfig {
            segment_len: 128,
            hop: 32,
            window: Window::Hann,
            scaling: SpectrogramScaling::Amplitude,
        },
    )
    .unwrap();
    let spec = PlotSpec::new(
        "Spectrogram: 100 Hz tone and one impact at 1 s",
        "time [s]",
        "frequency [Hz]",
    );
    let path = dir.join("spectrogram.png");
    let grid = Grid {
        x: &sg.times,
        y: &sg.freq,
        values: &sg.values,
        layout: GridLayout::XMajor,
    };
    heatmap_png(
        &path,
        &spec,
        &grid,
        HeatScale::Decibel {
            power: false,
            range_db: 60.0,
        },
        "amplitude [dB re max]",
    )
    .unwrap();
    keep(&path);
    let (w, h, px) = decode(&path);
    assert_eq!((w, h), (1200, 700));
    let top = column_of(&px[..], w, h, [253, 231, 37]);
    let main_top: Vec<u32> = top.iter().copied().filter(|&c| c < 1070).collect();
    println!(
        "top-colour columns {:?}..{:?}",
        main_top.first(),
        main_top.last()
    );
    assert!(!main_top.is_empty());
    assert!(
        main_top.iter().all(|&c| (515..=635).contains(&c)),
        "{main_top:?}"
    );
    assert!(!column_of(&px[..], w, h, [68, 1, 84]).is_empty());
    assert!(dark(&px, w, 0, 40) > 200, "caption missing");

    let chirp: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            (2.0 * std::f64::consts::PI * (20.0 * t + 40.0 * t * t)).cos()
        })
        .collect();
    let freqs = log_frequencies(10.0, 400.0, 160);
    let mut cwt = MorletCwt::new(n, fs, &freqs, OMEGA0).unwrap();
    let mut out = vec![0.0; freqs.len() * n];
    cwt.magnitude_into(&chirp, &mut out).unwrap();
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let mut spec = PlotSpec::new(
        "Morlet scalogram of a chirp 20 → 180 Hz",
        "time [s]",
        "frequency [Hz]",
    );
    spec.log_y = true;
    let path = dir.join("scalogram.png");
    heatmap_png(
        &path,
        &spec,
        &Grid {
            x: &t,
            y: &freqs,
            values: &out,
            layout: GridLayout::YMajor,
        },
        HeatScale::Linear,
        "|W| [1]",
    )
    .unwrap();
    keep(&path);
    assert_eq!(decode(&path).0, 1200);
    let e = heatmap_png(
        &dir.join("bad.png"),
        &spec,
        &Grid {
            x: &t,
            y: &freqs,
            values: &out[..10],
            layout: GridLayout::YMajor,
        },
        HeatScale::Linear,
        "",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("bad.png") && e.contains("grid of 4000 × 160 with 10 values"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Run `f` on a thread and fail if it has not returned within `secs`.
fn within<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(std::time::Duration::from_secs(secs))
        .expect("the plot did not return in time (hang) or panicked")
}

// Reference: issue 20. A channel whose values reach ±1e308 (hi − lo
// overflows to inf) or are all equal (zero span) used to give the plotter
// an infinite or empty axis range. Each such channel must now plot, as a
// time history, a line plot (linear and log) and a linear heat map, in well under the 60 s bound (a plot
// takes ~0.1 s), with no panic (a panic fails `within`) and a PNG of the
// requested size on disk.
#[test]
fn extreme_and_constant_channels_plot_in_bounded_time() {
    let dir = scratch("extreme");
    let cases: Vec<(&str, Vec<f64>)> = vec![
        ("huge", vec![1e308, -1e308, 1e308, -1e308, 0.0, f64::MAX]),
        ("constant", vec![2.5; 6]),
        ("constant_huge", vec![1e308; 6]),
        ("zero", vec![0.0; 6]),
        ("tiny_span", vec![1e10, 1e10 + 1e-6, 1e10, 1e10, 1e10, 1e10]),
    ];
    for (name, values) in cases {
        let text: String = std::iter::once(format!("time_s,{name}\n"))
            .chain(
                values
                    .iter()
                    .enumerate()
                    .map(|(i, v)| format!("{},{v:e}\n", i as f64 * 0.01)),
            )
            .collect();
        let rec =
            Recording::from_csv_str(&text, Path::new("x.csv"), &CsvOptions::default()).unwrap();
        assert_eq!(rec.channels[0].values, values, "{name}");
        let th = dir.join(format!("th_{name}.png"));
        let lp = dir.join(format!("lp_{name}.png"));
        let hm = dir.join(format!("hm_{name}.png"));
        let (th2, lp2, hm2) = (th.clone(), lp.clone(), hm.clone());
        within(60, move || {
            time_history_png(&th2, &rec, &[rec.channels[0].name.as_str()], "extreme").unwrap();
            let c = &rec.channels[0];
            let spec = PlotSpec::new("extreme", "time [s]", "value");
            let s = Series {
                label: &c.name,
                x: &rec.time,
                y: &c.values,
            };
            line_plot_png(&lp2, &spec, &[s]).unwrap();
            let mut log = PlotSpec::new("extreme, log", "time [s]", "value");
            log.log_y = true;
            let positive: Vec<f64> = c.values.iter().map(|v| v.abs().max(1e-300)).collect();
            let s = Series {
                label: &c.name,
                x: &rec.time,
                y: &positive,
            };
            line_plot_png(&lp2, &log, &[s]).unwrap();
            // The channel as a 2 × 3 grid on a linear colour scale.
            let grid = Grid {
                x: &[0.0, 1.0],
                y: &[10.0, 20.0, 30.0],
                values: &c.values,
                layout: GridLayout::XMajor,
            };
            let spec = PlotSpec::new("extreme grid", "time [s]", "frequency [Hz]");
            heatmap_png(&hm2, &spec, &grid, HeatScale::Linear, "value").unwrap();
        });
        assert_eq!(decode(&hm).0, 1200, "{name}");
        assert_eq!(decode(&lp).0, 1200, "{name}");
        assert!(decode(&th).1 >= 400, "{name}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
