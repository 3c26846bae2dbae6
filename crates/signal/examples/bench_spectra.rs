//! Read a recording and write its spectra (HDF5) and plots (PNG).
//!
//! ```text
//! cargo run -p clonk-signal --example bench_spectra -- \
//!     <the two-mass bench record, MultisineTypeA.csv> out/ \
//!     theta_mx=rad theta_my=rad omega_max=rad/s omega_may=rad/s iq_adx=A iq_refx=A
//! ```
//! Trailing `name=unit` pairs give the units of CSV columns whose header
//! states none.

use std::path::PathBuf;

use clonk_signal::recording::{CsvOptions, Recording};
use clonk_signal::report::{write_spectra, SpectraConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let input = PathBuf::from(
        args.next()
            .ok_or("usage: bench_spectra RECORDING [OUT_DIR]")?,
    );
    let out = PathBuf::from(args.next().unwrap_or_else(|| "out".into()));
    let mut opts = CsvOptions::default();
    for pair in args {
        let (name, unit) = pair.split_once('=').ok_or("units are given as name=unit")?;
        opts = opts.with_unit(name, unit);
    }
    let is_csv = input
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    let rec = if is_csv {
        Recording::from_csv(&input, &opts)?
    } else {
        Recording::read(&input)?
    };
    let written = write_spectra(&rec, &SpectraConfig::default(), &out)?;
    println!("{}", written.h5.display());
    for p in &written.plots {
        println!("{}", p.display());
    }
    Ok(())
}
