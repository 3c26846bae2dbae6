//! `clonk spectra RECORDING`: Welch PSD, amplitude spectrum and
//! spectrogram of each channel of a recording (CSV, WAV, UFF58 or a clonk
//! HDF5 run file), to `DIR/spectra.h5` and PNG plots.

use std::path::Path;

use clonk_signal::recording::Recording;
use clonk_signal::report::{write_spectra, SpectraConfig};

use crate::Outcome;

pub struct SpectraArgs<'a> {
    pub recording: &'a Path,
    pub channels: &'a [String],
    pub segment: usize,
    pub out: &'a Path,
    pub no_spectrograms: bool,
}

pub fn run(a: &SpectraArgs<'_>) -> anyhow::Result<Outcome> {
    // Checked here, in the words of the command line: the spectrum code
    // would refuse it later in its own (`FramePlan::new: frame length …`).
    if a.segment < 2 {
        eprintln!(
            "error: --segment {}: a Welch segment needs at least 2 samples (4096, the default, or another power of two is usual)",
            a.segment
        );
        return Ok(Outcome::BadInput);
    }
    let rec = match Recording::read(a.recording) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(Outcome::BadInput);
        }
    };
    let cfg = SpectraConfig {
        segment_len: a.segment,
        channels: a.channels.to_vec(),
        spectrograms: !a.no_spectrograms,
        ..SpectraConfig::default()
    };
    match write_spectra(&rec, &cfg, a.out) {
        Ok(out) => {
            println!(
                "{}: {} channels, {} samples{}",
                a.recording.display(),
                rec.channels.len(),
                rec.len(),
                rec.fs.map(|f| format!(" at {f:.6} Hz")).unwrap_or_default()
            );
            println!("wrote {}", out.h5.display());
            for p in &out.plots {
                println!("wrote {}", p.display());
            }
            Ok(Outcome::Ok)
        }
        Err(e) => {
            eprintln!("error: {e}");
            Ok(Outcome::BadInput)
        }
    }
}
