//! `torsion sweep` (placeholder: being built; it fails with a clear message until then).

use std::process::ExitCode;

/// Arguments of `torsion sweep`.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// Number of runs.
    #[arg(long, default_value_t = 1000)]
    pub runs: usize,
}

/// Run the subcommand.
pub fn main(_args: SweepArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("'torsion sweep' is not available yet")
}
