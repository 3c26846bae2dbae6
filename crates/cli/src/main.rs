//! `clonk`: flexible multibody dynamics for driveline clunk and clonk.
//!
//! Exit codes: 0 success, 1 a run failed, 2 bad input.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

mod check;
mod simulate;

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
}

/// How a command ended: success, a failed run, or bad input.
pub enum Outcome {
    Ok,
    Failed,
    BadInput,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let outcome = match cli.command {
        Command::Check { model } => check::run(&model),
        Command::Simulate { model, case, out } => simulate::run(&model, &case, &out),
        Command::Eigen { model, case, json } => simulate::eigen(&model, case.as_deref(), json),
    };
    match outcome {
        Ok(Outcome::Ok) => ExitCode::SUCCESS,
        Ok(Outcome::Failed) => ExitCode::from(1),
        Ok(Outcome::BadInput) => ExitCode::from(2),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
