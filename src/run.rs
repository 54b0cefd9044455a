//! `torsion run` (placeholder: being built; it fails with a clear message until then).

use std::process::ExitCode;

/// Arguments of `torsion run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Script files or folders (default: scripts/).
    pub paths: Vec<std::path::PathBuf>,
}

/// Run the subcommand.
pub fn main(_args: RunArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("'torsion run' is not available yet")
}
