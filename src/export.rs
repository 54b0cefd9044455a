//! `torsion export` (placeholder: being built; it fails with a clear message until then).

use std::process::ExitCode;

/// Arguments of `torsion export`.
#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// Block kind (see `torsion blocks`).
    pub kind: String,
}

/// Run the subcommand.
pub fn main(_args: ExportArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("'torsion export' is not available yet")
}
