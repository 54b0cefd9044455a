//! The built-in demonstration run (placeholder until the master lands).

use std::path::Path;

/// Run the demo and return the printed report.
pub fn run(_out: &Path) -> anyhow::Result<String> {
    anyhow::bail!("the demo needs the master")
}
