//! The `spectra` pipeline in one call: a recording in, an HDF5 run file
//! with its spectra and the PNG plots out. The command line is a thin
//! wrapper around [`write_spectra`].

use std::path::{Path, PathBuf};

use crate::error::{invalid, Result};
use crate::plot::{
    heatmap_png, line_plot_png, time_history_png, Grid, GridLayout, HeatScale, PlotSpec, Series,
};
use crate::recording::Recording;
use crate::spectrum::{
    amplitude_spectrum, stft, welch_psd, Detrend, SpectrogramScaling, StftConfig, WelchConfig,
    Window,
};
use clonk_h5::{Attr, FileKind, H5File};

/// Settings of [`write_spectra`].
#[derive(Debug, Clone, PartialEq)]
pub struct SpectraConfig {
    /// Welch segment length in samples; shortened to the largest power of
    /// two that fits a shorter record.
    pub segment_len: usize,
    /// Welch overlap in samples (`None`: half a segment).
    pub overlap: Option<usize>,
    /// Log frequency axis on the PSD plots.
    pub log_frequency: bool,
    /// Channels to analyse (empty: all).
    pub channels: Vec<String>,
    /// Draw a spectrogram heat map per channel.
    pub spectrograms: bool,
}

impl Default for SpectraConfig {
    fn default() -> Self {
        Self {
            segment_len: 4096,
            overlap: None,
            log_frequency: true,
            channels: Vec::new(),
            spectrograms: true,
        }
    }
}

/// What [`write_spectra`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectraOutput {
    pub h5: PathBuf,
    pub plots: Vec<PathBuf>,
}

fn slug(s: &str) -> String {
    let out: String = s
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let out = out.trim_matches('_');
    if out.is_empty() {
        "none".to_string()
    } else {
        out.to_string()
    }
}

/// Welch PSD, amplitude spectrum and spectrogram of each channel of a
/// uniformly sampled recording, written to `out/spectra.h5` (run-file
/// layout plus `/spectra/<channel>/…`, docs/hdf5-schema.md) with plots
/// `time_history.png`, `psd_<unit>.png` (one per unit: series of different
/// units never share axes) and `spectrogram_<channel>.png` (file stems from
/// [`clonk_h5::unique_file_stems`], so that no two channels share a file).
pub fn write_spectra(rec: &Recording, cfg: &SpectraConfig, out: &Path) -> Result<SpectraOutput> {
    let fs = rec.fs.ok_or_else(|| {
        invalid(
            "write_spectra",
            format!(
                "{}: time stamps are not uniform; spectra need a constant sample rate",
                rec.source.display()
            ),
        )
    })?;
    let chans = if cfg.channels.is_empty() {
        rec.channels.iter().collect::<Vec<_>>()
    } else {
        cfg.channels
            .iter()
            .map(|n| rec.channel(n))
            .collect::<Result<Vec<_>>>()?
    };
    if chans.is_empty() {
        return Err(invalid("write_spectra", "the recording has no channels"));
    }
    let n = rec.len();
    let mut seg = cfg.segment_len;
    if seg > n {
        seg = 1usize << (usize::BITS - 1 - n.max(2).leading_zeros());
    }
    let overlap = cfg.overlap.unwrap_or(seg / 2);
    let welch = WelchConfig {
        segment_len: seg,
        overlap,
        window: Window::Hann,
        detrend: Detrend::Mean,
    };
    std::fs::create_dir_all(out).map_err(|source| crate::SignalError::Io {
        file: out.to_path_buf(),
        action: "create the output directory",
        source,
    })?;

    let mut file = H5File::of_kind(FileKind::Run);
    rec.add_to_h5(&mut file, "run")?;
    file.set_attr("run", "source", Attr::Str(rec.source.display().to_string()))?;
    let mut plots = Vec::new();
    let names: Vec<&str> = chans.iter().map(|c| c.name.as_str()).take(8).collect();
    let th = out.join("time_history.png");
    time_history_png(&th, rec, &names, &rec.source.display().to_string())?;
    plots.push(th);

    // File stems of the spectrograms: the channel names, kept as they are
    // where usable and made distinct (`a.b` and `a_b` must not share a PNG).
    let stems =
        clonk_h5::unique_file_stems(&chans.iter().map(|c| c.name.as_str()).collect::<Vec<_>>());
    let mut psds = Vec::new();
    for (c, stem) in chans.iter().zip(&stems) {
        let g = format!("spectra/{}", c.name);
        let psd = welch_psd(&c.values, fs, &welch)?;
        let b = psd.freq.len();
        file.add_f64(
            &format!("{g}/freq"),
            &psd.freq,
            &[b],
            "Hz",
            "Welch bin frequencies",
        )?;
        file.add_f64(
            &format!("{g}/psd"),
            &psd.psd,
            &[b],
            &format!("({})^2/Hz", c.unit),
            "one-sided Welch PSD, Hann window, segment mean removed",
        )?;
        file.set_attr(&format!("{g}/psd"), "window", Attr::Str("hann".into()))?;
        file.set_attr(&format!("{g}/psd"), "segment_len", Attr::I64(seg as i64))?;
        file.set_attr(&format!("{g}/psd"), "overlap", Attr::I64(overlap as i64))?;
        file.set_attr(
            &format!("{g}/psd"),
            "segments",
            Attr::I64(psd.segments as i64),
        )?;
        let amp = amplitude_spectrum(&c.values, fs, Window::Hann)?;
        let a = amp.freq.len();
        file.add_f64(
            &format!("{g}/amplitude_freq"),
            &amp.freq,
            &[a],
            "Hz",
            "bin frequencies of the whole-record spectrum",
        )?;
        file.add_f64(
            &format!("{g}/amplitude"),
            &amp.values,
            &[a],
            &c.unit,
            "peak amplitude spectrum of the whole record, Hann window",
        )?;
        if cfg.spectrograms {
            let sg_len = (seg / 4).max(16).min(n);
            let sg = stft(
                &c.values,
                fs,
                &StftConfig {
                    segment_len: sg_len,
                    hop: (sg_len / 4).max(1),
                    window: Window::Hann,
                    scaling: SpectrogramScaling::Amplitude,
                },
            )?;
            let (t, fb) = (sg.times.len(), sg.freq.len());
            file.add_f64(
                &format!("{g}/spectrogram/time"),
                &sg.times,
                &[t],
                "s",
                "frame centre times",
            )?;
            file.add_f64(
                &format!("{g}/spectrogram/freq"),
                &sg.freq,
                &[fb],
                "Hz",
                "bin frequencies",
            )?;
            file.add_f64(
                &format!("{g}/spectrogram/amplitude"),
                &sg.values,
                &[t, fb],
                &c.unit,
                "STFT peak amplitude, Hann window, frames × bins",
            )?;
            let path = out.join(format!("spectrogram_{stem}.png"));
            let spec = PlotSpec::new(
                &format!(
                    "Spectrogram of {} (Hann {sg_len}, hop {})",
                    c.name,
                    (sg_len / 4).max(1)
                ),
                "time [s]",
                "frequency [Hz]",
            );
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
                    range_db: 80.0,
                },
                &format!("amplitude [dB re max, {}]", c.unit),
            )?;
            plots.push(path);
        }
        psds.push((c, psd));
    }
    // One PSD plot per unit.
    let mut units: Vec<&str> = psds.iter().map(|(c, _)| c.unit.as_str()).collect();
    units.dedup();
    units.sort_unstable();
    units.dedup();
    // Units are slugged (`m/s` → `m_s`) and then made distinct (`m.s` and
    // `m/s` both slug to `m_s`).
    let unit_stems =
        clonk_h5::unique_file_stems(&units.iter().map(|u| slug(u)).collect::<Vec<_>>());
    for (unit, stem) in units.into_iter().zip(&unit_stems) {
        let series: Vec<Series> = psds
            .iter()
            .filter(|(c, _)| c.unit == unit)
            .map(|(c, p)| Series {
                label: &c.name,
                x: &p.freq,
                y: &p.psd,
            })
            .collect();
        let mut spec = PlotSpec::new(
            &format!("Welch PSD (Hann {seg}, overlap {overlap})"),
            "frequency [Hz]",
            &format!("PSD [({unit})²/Hz]"),
        );
        spec.log_x = cfg.log_frequency;
        spec.log_y = true;
        let path = out.join(format!("psd_{stem}.png"));
        line_plot_png(&path, &spec, &series)?;
        plots.push(path);
    }
    let h5 = out.join("spectra.h5");
    file.write(&h5)?;
    Ok(SpectraOutput { h5, plots })
}
