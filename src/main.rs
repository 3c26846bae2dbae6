//! `clonk`: flexible multibody dynamics for driveline clunk and clonk.
//!
//! Exit codes: 0 success, 1 a run failed, 2 bad input.

fn main() -> std::process::ExitCode {
    clonk_cli::main()
}
