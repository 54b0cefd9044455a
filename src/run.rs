//! `torsion run [PATH...] [--out DIR] [--filter TEXT] [--threads N] [--shard K/N] [--timeout S]
//! [--max-output BYTES] [--max-runs N] [--max-memory BYTES] [--allow-read DIR]`: the rhai experiment scripts through
//! [`torsion_script::run_all`] (the runner lives in the `torsion-script` library; see
//! `docs/scripting.md` and the limits in `docs/reliability.md`). Prints the table and
//! `N passed, M failed`; exit code 1 on any failure.

use crate::cli;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Largest `--timeout` (s): one day.
pub const MAX_TIMEOUT_S: f64 = 86_400.0;
/// Largest `--max-output` (bytes): 1 TiB.
pub const MAX_OUTPUT_BYTES: u64 = 1 << 40;
/// Largest `--max-runs`.
pub const MAX_RUNS: u64 = 1_000_000;
/// Smallest `--max-memory` (bytes): 16 MiB.
pub const MIN_MEMORY_BYTES: u64 = 16 << 20;
/// Largest `--max-memory` (bytes): 1 TiB.
pub const MAX_MEMORY_BYTES: u64 = 1 << 40;

/// Arguments of `torsion run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Script files or folders (default: scripts/).
    pub paths: Vec<PathBuf>,
    /// Output folder: one sub-folder per script (CSV, SVG, log) and summary.json.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Run only scripts whose file name contains this text.
    #[arg(long)]
    pub filter: Option<String>,
    /// Threads and shard of the scripts' studies (`docs/studies.md`).
    #[command(flatten)]
    pub study: crate::study::StudyArgs,
    /// Wall-time limit of each script, in seconds (0, 86400].
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true,
          default_value_t = torsion_script::runner::DEFAULT_TIMEOUT_S as f64,
          value_parser = cli::positive_f64(MAX_TIMEOUT_S, "s"))]
    pub timeout: f64,
    /// Bytes each script may write (CSV, SVG, FMU), [1, 2^40].
    #[arg(long, value_name = "BYTES", allow_negative_numbers = true,
          default_value_t = torsion_script::runner::DEFAULT_MAX_OUTPUT,
          value_parser = cli::u64_in(1, MAX_OUTPUT_BYTES))]
    pub max_output: u64,
    /// Output files (runs, tables, figures, FMUs) each script may write, [1, 1000000].
    #[arg(long, value_name = "N", allow_negative_numbers = true,
          default_value_t = torsion_script::runner::DEFAULT_MAX_RUNS,
          value_parser = cli::u64_in(1, MAX_RUNS))]
    pub max_runs: u64,
    /// Heap bytes each script may add (strings, arrays, maps, tables, runs in flight), [2^24, 2^40].
    #[arg(long, value_name = "BYTES", allow_negative_numbers = true,
          default_value_t = torsion_script::runner::DEFAULT_MAX_MEMORY,
          value_parser = cli::u64_in(MIN_MEMORY_BYTES, MAX_MEMORY_BYTES))]
    pub max_memory: u64,
    /// A folder scripts may read besides their own (repeatable; must exist).
    #[arg(long, value_name = "DIR")]
    pub allow_read: Vec<PathBuf>,
    /// Run every FMU instance in a host process of its own (as `isolate: true`; docs/fmi.md, "Isolation").
    #[arg(long)]
    pub isolate_fmus: bool,
    /// Run every `sys.run` and study by the system's generated code (built once per structure with
    /// cargo; docs/codegen.md): the same CSVs, or an error naming what is not supported.
    #[arg(long)]
    pub compiled: bool,
}

/// Run the subcommand.
pub fn main(args: RunArgs) -> anyhow::Result<ExitCode> {
    args.study.apply()?;
    if args.isolate_fmus {
        torsion_master::desc::set_isolate_all_fmus(true);
    }
    torsion_script::api::system::set_compiled(args.compiled);
    for d in &args.allow_read {
        if !d.is_dir() {
            anyhow::bail!("--allow-read {}: not an existing folder", d.display());
        }
    }
    cli::no_duplicates("--allow-read", &args.allow_read, |p| p.display().to_string())?;
    let paths = if args.paths.is_empty() { vec![PathBuf::from("scripts")] } else { args.paths };
    let limits = torsion_script::Limits {
        timeout: Duration::from_secs_f64(args.timeout),
        max_output_bytes: args.max_output,
        max_runs: args.max_runs,
        max_memory: args.max_memory,
        ..torsion_script::Limits::default()
    };
    let opts = torsion_script::RunnerOptions {
        paths,
        out: args.out,
        filter: args.filter,
        limits,
        progress: std::io::stderr().is_terminal(),
        allow_read: args.allow_read,
    };
    let summary = torsion_script::run_all(&opts)?;
    cli::print(&summary.table())?;
    cli::print(&format!("summary: {}\n", opts.out.join("summary.json").display()))?;
    Ok(if summary.success() { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}
