//! `torsion simulate FILE.json [--t-end T] [--out DIR] [--name NAME]`: build and run a saved
//! [`SystemDesc`] and write its recording as `DIR/NAME.csv` — the same writer, header and bytes
//! as a script's `sys.run(t_end, NAME)` of the same description. A `FILE.ssp` (or a folder with
//! `SystemStructure.ssd`) is imported first (`torsion_ssp::import`, docs/ssp.md). The master's
//! warnings (`System::warnings`) go to stderr.

use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;
use torsion_master::SystemDesc;

/// Arguments of `torsion simulate`.
#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// The system description (JSON, as written by a script's `sys.save(...)`), or an SSP archive (.ssp).
    pub file: PathBuf,
    /// Stop time (s); default: the description's `stop_time`.
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    pub t_end: Option<f64>,
    /// Output folder (created).
    #[arg(long, default_value = "out", value_name = "DIR")]
    pub out: PathBuf,
    /// Name of the CSV file (without `.csv`); default: the description file's stem.
    #[arg(long, value_name = "NAME")]
    pub name: Option<String>,
    /// Run every FMU instance in a host process of its own (as `isolate: true`; docs/fmi.md, "Isolation").
    #[arg(long)]
    pub isolate_fmus: bool,
}

/// What `simulate` did.
#[derive(Debug)]
pub struct Simulated {
    /// The CSV written.
    pub csv: PathBuf,
    /// Base steps taken.
    pub steps: u64,
    /// The end time run to (s).
    pub t_end: f64,
}

/// Load `args.file`, run it to the stop time, write the CSV.
pub fn simulate(args: &SimulateArgs) -> anyhow::Result<Simulated> {
    if args.isolate_fmus {
        torsion_master::desc::set_isolate_all_fmus(true);
    }
    let is_ssp = args.file.extension().is_some_and(|e| e == "ssp") || args.file.is_dir();
    let desc = if is_ssp { torsion_ssp::import(&args.file)? } else { SystemDesc::load(&args.file)? };
    let t_end = match (args.t_end, desc.stop_time) {
        (Some(t), _) | (None, Some(t)) => t,
        (None, None) => anyhow::bail!(
            "{}: no stop time: give --t-end T (s) or set \"stop_time\" in the description",
            args.file.display()
        ),
    };
    let name = match &args.name {
        Some(n) => n.clone(),
        None => args.file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "run".into()),
    };
    if name.is_empty() || name.starts_with('.') || !name.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
    {
        anyhow::bail!("--name '{name}' is not allowed: use letters, digits, '_', '-', '.' (not first)");
    }
    let sim = desc.simulate(t_end, |_| {}).with_context(|| format!("simulating {}", args.file.display()))?;
    for w in &sim.warnings {
        eprintln!("warning: {}: {w}", args.file.display());
    }
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let csv = args.out.join(format!("{name}.csv"));
    sim.recorder.write_csv(&csv)?;
    Ok(Simulated { csv, steps: sim.result.step_count, t_end })
}

/// The subcommand: print what was written.
pub fn main(args: SimulateArgs) -> anyhow::Result<ExitCode> {
    let s = simulate(&args)?;
    println!("{}: {} base steps to t = {} s, wrote {}", args.file.display(), s.steps, s.t_end, s.csv.display());
    Ok(ExitCode::SUCCESS)
}
