//! Read a recording, plot its time histories and Welch PSDs, and write
//! the channels and spectra to a clonk HDF5 file.
//!
//! ```text
//! cargo run -p clonk-signal --example bench_spectra -- \
//!     ../shared/data/real/two_mass_bench/MultisineTypeA.csv out/
//! ```

use std::path::PathBuf;

use clonk_signal::h5::H5File;
use clonk_signal::plot::{line_plot_png, time_history_png, PlotSpec, Series};
use clonk_signal::recording::Recording;
use clonk_signal::spectrum::{welch_psd, WelchConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let input = PathBuf::from(
        args.next()
            .ok_or("usage: bench_spectra RECORDING [OUT_DIR]")?,
    );
    let out = PathBuf::from(args.next().unwrap_or_else(|| "out".into()));
    std::fs::create_dir_all(&out)?;
    let rec = Recording::read(&input)?;
    let fs = rec.fs.ok_or("the recording is not uniformly sampled")?;
    let names: Vec<&str> = rec.channels.iter().map(|c| c.name.as_str()).collect();
    time_history_png(
        &out.join("time_history.png"),
        &rec,
        &names[..names.len().min(4)],
        &format!("{}", input.display()),
    )?;

    let mut file = H5File::of_kind(clonk_signal::h5::FileKind::Run);
    rec.add_to_h5(&mut file, "run")?;
    let mut spectra = Vec::new();
    for c in &rec.channels {
        let psd = welch_psd(&c.values, fs, &WelchConfig::hann(4096))?;
        let n = psd.freq.len();
        file.add_f64(
            &format!("spectra/{}/freq", c.name),
            &psd.freq,
            &[n],
            "Hz",
            "bin frequencies",
        )?;
        file.add_f64(
            &format!("spectra/{}/psd", c.name),
            &psd.psd,
            &[n],
            &format!("({})^2/Hz", c.unit),
            "Welch PSD, Hann, 50 % overlap",
        )?;
        println!(
            "{:>10} [{}]: rms {:.4e} over {} segments",
            c.name,
            c.unit,
            psd.integral().sqrt(),
            psd.segments
        );
        spectra.push((c.name.clone(), psd));
    }
    file.write(&out.join("spectra.h5"))?;
    let series: Vec<Series> = spectra
        .iter()
        .filter(|(n, _)| n.starts_with("omega"))
        .map(|(n, p)| Series {
            label: n,
            x: &p.freq,
            y: &p.psd,
        })
        .collect();
    if !series.is_empty() {
        let mut spec = PlotSpec::new(
            "Welch PSD, Hann 4096, 50 % overlap",
            "frequency [Hz]",
            "PSD [unit²/Hz]",
        );
        spec.log_x = true;
        spec.log_y = true;
        line_plot_png(&out.join("psd.png"), &spec, &series)?;
    }
    println!("wrote {}", out.display());
    Ok(())
}
