//! `torsion codegen FILE.json --out DIR [--only INSTANCE] [--name NAME]`: a saved system
//! description as a `no_std` Rust crate with a C API (`torsion_codegen`, docs/codegen.md).

use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
/// Arguments of `torsion codegen`.
pub struct CodegenArgs {
    /// The system description (JSON, `torsion-system`).
    pub file: PathBuf,
    /// Folder of the generated crate: new, empty, or written by an earlier `torsion codegen`.
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: PathBuf,
    /// Generate this one instance (e.g. the controller `ctrl`): its inputs in, its outputs out,
    /// one step one sample at its sample time; the crate is then `torsion_<INSTANCE>`.
    #[arg(long, value_name = "INSTANCE")]
    pub only: Option<String>,
    /// The `<name>` of `torsion_<name>` for a whole system; default: the file's stem.
    #[arg(long, value_name = "NAME", conflicts_with = "only")]
    pub name: Option<String>,
}

/// Generate the crate of `a.file` into `a.out`.
pub fn main(a: CodegenArgs) -> anyhow::Result<ExitCode> {
    let desc = torsion_master::SystemDesc::load(&a.file)?;
    let stem = a.file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let name = a.name.unwrap_or(stem);
    let g = torsion_codegen::generate(&desc, &name, a.only.as_deref())?;
    let files = g.write(&a.out)?;
    println!(
        "wrote crate torsion_{} in {} ({} files; C header include/torsion_{}.h; build: cargo build --release)",
        g.name,
        a.out.display(),
        files.len(),
        g.name
    );
    Ok(ExitCode::SUCCESS)
}
