//! The superelement file (docs/hdf5-schema.md, "Superelement file").
//!
//! References: the in-memory superelement itself (a round trip must give it
//! back bit for bit: every f64 is stored as IEEE binary64); a second
//! reduction of the same input (reproducibility: the same bytes); and the
//! HDF5 integrity rules (superblock end-of-file address, fletcher32 on
//! every dataset) for damaged files; libhdf5 via scripts/check_h5.py when
//! h5py is installed.

mod common;

use std::path::PathBuf;

use clonk_cms::{io, reduce, ModeSelection, ReduceOptions, Superelement};

fn small() -> Superelement {
    // front tube geometry, 16 × 12 quads: small and quick
    let (model, a, b) = common::generated(0.03862, 0.589, 16, 12);
    let mut opts: ReduceOptions =
        common::options("front_tube", a, b, ModeSelection::MaxFrequency(6000.0));
    // an output ring node at mid-span (ring 6, node 0 of the generator)
    opts.outputs.push(("mid_0".into(), 6 * 16));
    reduce(&model, &opts).unwrap().0
}

fn dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("clonk_cms_{test}_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn round_trip_is_exact_and_output_reproducible() {
    let se = small();
    assert!(se.modes() > 6);
    assert_eq!(se.outputs.len(), 1);
    let d = dir("round_trip");
    let p = d.join("front_tube.se.h5");
    io::write(&se, &p).unwrap();
    let back = io::read(&p).unwrap();
    assert_eq!(back, se);
    // the same input gives the same bytes
    let again = small();
    assert_eq!(io::to_bytes(&again).unwrap(), std::fs::read(&p).unwrap());
    // libhdf5 reads it (skipped when h5py is missing: exit status 2)
    let script = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scripts/check_h5.py"
    ));
    if let Ok(out) = std::process::Command::new("python3")
        .arg(&script)
        .arg(&p)
        .output()
    {
        match out.status.code() {
            Some(0) => eprintln!("check_h5.py: ok"),
            Some(2) => eprintln!(
                "check_h5.py skipped: {}",
                String::from_utf8_lossy(&out.stderr)
            ),
            other => panic!(
                "check_h5.py failed ({other:?}): {}{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            ),
        }
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn truncated_and_corrupt_files_are_refused() {
    let se = small();
    let bytes = io::to_bytes(&se).unwrap();
    let d = dir("damaged");
    // truncated
    let p = d.join("truncated.se.h5");
    std::fs::write(&p, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let e = io::read(&p).unwrap_err().to_string();
    eprintln!("truncated: {e}");
    assert!(e.contains("truncated.se.h5"), "{e}");
    // one byte flipped in the middle of the data
    let p = d.join("corrupt.se.h5");
    let mut b = bytes.clone();
    let mid = b.len() / 2;
    b[mid] ^= 0x5a;
    std::fs::write(&p, &b).unwrap();
    let e = io::read(&p).unwrap_err().to_string();
    eprintln!("corrupt: {e}");
    assert!(e.contains("corrupt.se.h5"), "{e}");
    // not an HDF5 file at all
    let p = d.join("text.se.h5");
    std::fs::write(&p, b"this is not a superelement").unwrap();
    let e = io::read(&p).unwrap_err().to_string();
    assert!(e.contains("text.se.h5"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}
