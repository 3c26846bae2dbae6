//! `clonk`: flexible multibody dynamics for driveline clunk and clonk.
//!
//! Exit codes: 0 success, 1 a run failed, 2 bad input.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

mod check;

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
