//! The `clonk` command line: argument parsing, calls into the library
//! crates, and printing. No physics and no file formats live here.
//!
//! Exit codes: 0 success, 1 a run failed, 2 bad input.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

mod check;
mod common;
mod diagnose;
mod fit;
mod gear;
mod mesh;
mod modes;
mod reduce;
mod simulate;
mod spectra;
mod sweep;
mod units;

#[derive(Parser)]
#[command(name = "clonk", version, about = "Flexible multibody dynamics for driveline clunk and clonk", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a model file and print its degree-of-freedom bookkeeping.
    Check {
        /// The model file (TOML).
        model: PathBuf,
    },
    /// Generate meshes.
    Mesh {
        #[command(subcommand)]
        what: MeshCommand,
    },
    /// Natural modes of a flexible component (shell FE, shift-invert
    /// Lanczos), classified as torsional, axial, bending or shell (n, m).
    Modes {
        /// The component file (TOML, `[component]`).
        component: PathBuf,
        /// All modes below this frequency (`12kHz`, `12000`); default: the
        /// component file's `modes.fmax`.
        #[arg(long)]
        fmax: Option<String>,
        /// The lowest N modes instead.
        #[arg(long)]
        count: Option<usize>,
        /// Output directory for modes.csv and modes.h5.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Solve as one sparse problem even when the clamped component is
        /// rotationally periodic (the harmonic solver is the default).
        #[arg(long)]
        no_cyclic: bool,
    },
    /// Craig–Bampton superelement of a flexible component (orthonormal
    /// elastic modes, floating-frame inertia invariants) as an HDF5 file.
    Reduce {
        /// The component file (TOML, `[component]`).
        component: PathBuf,
        /// The superelement file to write (`meshes/NAME.se.h5`).
        #[arg(long)]
        out: PathBuf,
        /// Keep N elastic modes (default: the component file's `modes.count`).
        #[arg(long)]
        count: Option<usize>,
        /// Keep the fixed-interface modes below this frequency (`12kHz`).
        #[arg(long)]
        fmax: Option<String>,
        /// Solve the interior as one sparse problem even when it is
        /// rotationally periodic (the harmonic solver is the default).
        #[arg(long)]
        no_cyclic: bool,
    },
    /// ISO 6336-1 mesh stiffness of one gear pair, and its stiffness curve.
    Gear {
        /// A gear-pair file (TOML, `[gear_pair]`).
        file: PathBuf,
        /// Print the figures as JSON (ISO units: mm, N/(mm um)).
        #[arg(long)]
        json: bool,
        /// Write the stiffness over one mesh period as CSV.
        #[arg(long)]
        curve: Option<PathBuf>,
        /// Samples of the curve.
        #[arg(long, default_value_t = 360)]
        samples: usize,
    },
    /// Spectra of a recording (CSV, WAV, UFF58, clonk HDF5): Welch PSD,
    /// amplitude spectrum, spectrogram, as HDF5 and PNG plots.
    Spectra {
        /// The recording.
        recording: PathBuf,
        /// Channels to analyse (repeatable; default all).
        #[arg(long = "channel")]
        channels: Vec<String>,
        /// Welch segment length in samples.
        #[arg(long, default_value_t = 4096)]
        segment: usize,
        /// Skip the spectrogram plots.
        #[arg(long)]
        no_spectrograms: bool,
        /// Output directory.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// Run a load case: static equilibrium, transient, DIR/run.h5 and DIR/run.png.
    Simulate {
        /// The model file (TOML).
        model: PathBuf,
        /// The load case to run.
        #[arg(long)]
        case: String,
        /// Output directory.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// Linearised damped frequencies, damping ratios and mode shapes.
    Eigen {
        /// The model file (TOML).
        model: PathBuf,
        /// The load case whose initial state to linearise about (default: the first).
        #[arg(long)]
        case: Option<String>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Fit model parameters to modal targets (`clonk eigen`'s linearisation)
    /// and write the updated model file.
    Fit {
        /// The model file (TOML).
        model: PathBuf,
        /// The load case whose initial state to linearise about.
        #[arg(long)]
        case: String,
        /// The targets file (TOML, `[target]` with `[[target.mode]]`).
        #[arg(long)]
        targets: PathBuf,
        /// A fitted parameter: `PATH=init[:positive|:LO..HI|:>LO|:<HI]` (SI).
        #[arg(long = "param", required = true, allow_hyphen_values = true)]
        params: Vec<String>,
        /// The updated model file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Diagnose a mismatch between a model and a recording: recalibrate,
    /// locate, name the left-out physics, fit it, and report the fit on a
    /// held-out part (`DIR/report.json`, `report.html`, `updated_model.toml`).
    Diagnose {
        /// The model file (TOML).
        model: PathBuf,
        /// The load case the recording was taken under.
        #[arg(long)]
        case: String,
        /// The recording (CSV, HDF5, UFF 58 or WAV; channels named as the
        /// model's sensors).
        #[arg(long)]
        recording: PathBuf,
        /// The output directory.
        #[arg(long)]
        out: PathBuf,
        /// Held-out fraction of the recording (its end).
        #[arg(long, default_value_t = 0.3)]
        held_out: f64,
        /// Largest number of effects combined.
        #[arg(long, default_value_t = 2)]
        max_effects: usize,
    },
    /// Parameter sweep of a load case (`clonk sweep MODEL --case NAME --over
    /// PATH=values --metric M --out FILE.h5`), or `clonk sweep merge FILES --out FILE.h5`.
    #[command(disable_help_flag = true)]
    Sweep {
        /// Arguments (see `clonk sweep --help`).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
}

#[derive(Subcommand)]
enum MeshCommand {
    /// A structured quad mesh (4- or 9-node) of a thin tube along x, as
    /// Gmsh 4.1 with physical groups `wall`, `end_a` (x = 0) and `end_b`
    /// (x = L).
    Tube {
        /// Mean radius (`38.62mm`, or metres).
        #[arg(long, allow_hyphen_values = true)]
        radius: String,
        /// Length (`589mm`, or metres).
        #[arg(long, allow_hyphen_values = true)]
        length: String,
        /// Elements around the circumference.
        #[arg(long)]
        around: usize,
        /// Elements along the axis.
        #[arg(long)]
        along: usize,
        /// Element order: 1 for 4-node MITC4 quads, 2 for 9-node MITC9
        /// quads (curved, converge as h⁴ in frequency).
        #[arg(long, default_value_t = 1)]
        order: usize,
        /// Output file (.msh).
        #[arg(long)]
        out: PathBuf,
    },
}

/// How a command ended: success, a failed run, or bad input.
pub enum Outcome {
    Ok,
    Failed,
    BadInput,
    /// Stopped by a signal, results so far kept (exit 130, as a shell
    /// reports SIGINT).
    Interrupted,
}

/// Runs the command line of this process and returns its exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let outcome = match cli.command {
        Command::Check { model } => check::run(&model),
        Command::Mesh {
            what:
                MeshCommand::Tube {
                    radius,
                    length,
                    around,
                    along,
                    order,
                    out,
                },
        } => mesh::tube(&mesh::TubeArgs {
            radius: &radius,
            length: &length,
            around,
            along,
            order,
            out: &out,
        }),
        Command::Modes {
            component,
            fmax,
            count,
            out,
            no_cyclic,
        } => modes::run(&modes::ModesArgs {
            component: &component,
            fmax: fmax.as_deref(),
            count,
            out: &out,
            cyclic: !no_cyclic,
        }),
        Command::Reduce {
            component,
            out,
            count,
            fmax,
            no_cyclic,
        } => reduce::run(&reduce::ReduceArgs {
            component: &component,
            out: &out,
            count,
            fmax: fmax.as_deref(),
            cyclic: !no_cyclic,
        }),
        Command::Gear {
            file,
            json,
            curve,
            samples,
        } => gear::run(&gear::GearArgs {
            file: &file,
            json,
            curve: curve.as_deref(),
            samples,
        }),
        Command::Spectra {
            recording,
            channels,
            segment,
            no_spectrograms,
            out,
        } => spectra::run(&spectra::SpectraArgs {
            recording: &recording,
            channels: &channels,
            segment,
            out: &out,
            no_spectrograms,
        }),
        Command::Simulate { model, case, out } => simulate::run(&model, &case, &out),
        Command::Eigen { model, case, json } => simulate::eigen(&model, case.as_deref(), json),
        Command::Sweep { args } => sweep::main(&args),
        Command::Diagnose {
            model,
            case,
            recording,
            out,
            held_out,
            max_effects,
        } => diagnose::run(&diagnose::DiagnoseArgs {
            model: &model,
            case: &case,
            recording: &recording,
            out: &out,
            held_out,
            max_effects,
        }),
        Command::Fit {
            model,
            case,
            targets,
            params,
            out,
        } => fit::run(&fit::FitArgs {
            model: &model,
            case: &case,
            targets: &targets,
            params: &params,
            out: &out,
        }),
    };
    match outcome {
        Ok(Outcome::Ok) => ExitCode::SUCCESS,
        Ok(Outcome::Failed) => ExitCode::from(1),
        Ok(Outcome::BadInput) => ExitCode::from(2),
        Ok(Outcome::Interrupted) => ExitCode::from(130),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
