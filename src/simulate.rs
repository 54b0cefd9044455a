//! `torsion simulate FILE.json [--t-end T] [--out DIR] [--name NAME] [--max-steps N]
//! [--max-values N] [--max-output BYTES] [--compiled]`: build and run a saved [`SystemDesc`] and write its
//! recording as `DIR/NAME.csv` — the same writer, header and bytes as a script's
//! `sys.run(t_end, NAME)` of the same description. A `FILE.ssp` (or a folder with
//! `SystemStructure.ssd`) is imported first (`torsion_ssp::import`, docs/ssp.md). The master's
//! warnings (`System::warnings`) go to stderr. The run is bounded like a script's run (base
//! steps, recorded values: checked before anything is allocated) and its CSV by
//! `--max-output` (the writer stops there and leaves no file). An instance that ends the
//! simulation (an FMU's `terminateSimulation`; docs/fmi.md) ends the run there: the CSV holds
//! the rows up to that point, stderr and the summary line say which instance ended it and when.
//! `--compiled` runs the system's generated code instead of the master
//! (`torsion_codegen::compiled`, docs/codegen.md): the same CSV bytes.

use anyhow::Context;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use torsion_master::SystemDesc;
use torsion_script::Limits;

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
    /// Most base steps of the run (the limit of a script's `run`).
    #[arg(long, value_name = "N", default_value_t = Limits::default().max_steps)]
    pub max_steps: u64,
    /// Most recorded values (rows × columns) of the run.
    #[arg(long, value_name = "N", default_value_t = Limits::default().max_values)]
    pub max_values: u64,
    /// Most bytes of the CSV written.
    #[arg(long, value_name = "BYTES", default_value_t = torsion_script::runner::DEFAULT_MAX_OUTPUT)]
    pub max_output: u64,
    /// Run every FMU instance in a host process of its own (as `isolate: true`; docs/fmi.md, "Isolation").
    #[arg(long)]
    pub isolate_fmus: bool,
    /// Run the generated code of the system (built once per structure with cargo, cached; docs/codegen.md).
    #[arg(long, conflicts_with = "isolate_fmus")]
    pub compiled: bool,
}

impl SimulateArgs {
    /// `simulate FILE [--t-end T] --out DIR` with the default name and limits.
    pub fn new(file: PathBuf, t_end: Option<f64>, out: PathBuf) -> Self {
        let l = Limits::default();
        SimulateArgs {
            file,
            t_end,
            out,
            name: None,
            max_steps: l.max_steps,
            max_values: l.max_values,
            max_output: torsion_script::runner::DEFAULT_MAX_OUTPUT,
            isolate_fmus: false,
            compiled: false,
        }
    }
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
    /// An instance ended the simulation before `t_end`.
    pub ended: Option<torsion_master::Ended>,
}

/// A writer that refuses to pass `max` bytes.
struct Bounded<W> {
    w: W,
    left: u64,
    max: u64,
}

impl<W: Write> Write for Bounded<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if buf.len() as u64 > self.left {
            return Err(std::io::Error::other(format!(
                "output limit: the CSV would be more than {} bytes (`--max-output BYTES` changes it)",
                self.max
            )));
        }
        let n = self.w.write(buf)?;
        self.left -= n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.w.flush()
    }
}

/// Refuse a run past the step or value limits, before anything is built or allocated.
fn check_limits(desc: &SystemDesc, t_end: f64, args: &SimulateArgs) -> anyhow::Result<()> {
    use torsion_core::Num;
    let approx = (t_end - desc.start_time) / desc.base_step;
    if approx.is_finite() && approx > args.max_steps as f64 + 0.5 {
        anyhow::bail!(
            "--t-end {}: the run takes {} base steps of h = {} s, more than the limit of {} (`--max-steps N` changes it)",
            Num(t_end),
            Num(approx.round()),
            Num(desc.base_step),
            args.max_steps
        );
    }
    let steps = desc.steps_to(t_end)?;
    let values = (steps as f64 / desc.recording.every.max(1) as f64 + 1.0) * (desc.recording.vars.len() as f64 + 1.0);
    if values > args.max_values as f64 {
        anyhow::bail!(
            "--t-end {}: the run would record {} values, more than the limit of {} (`--max-values N` changes it; or record fewer variables or every n-th step)",
            Num(t_end),
            Num(values),
            args.max_values
        );
    }
    Ok(())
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
        anyhow::bail!(
            "--name '{}' is not allowed: use letters, digits, '_', '-', '.' (not first)",
            torsion_core::clip_text(&name, torsion_core::MAX_ECHO_CHARS)
        );
    }
    check_limits(&desc, t_end, args).with_context(|| format!("simulating {}", args.file.display()))?;
    torsion_core::output::output_dir(&args.out).context("--out")?;
    let csv = args.out.join(format!("{name}.csv"));
    torsion_core::output::check_target(&csv, torsion_core::output::Replace::Listed)?;
    let (recorder, steps, ended) = if args.compiled {
        let cache = torsion_codegen::compiled::Cache::default_dir()?;
        let (rec, _) = torsion_codegen::compiled::simulate(&desc, t_end, &cache)
            .with_context(|| format!("simulating {} compiled", args.file.display()))?;
        (rec, desc.steps_to(t_end)?, None)
    } else {
        let sim = desc.simulate(t_end, |_| {}).with_context(|| format!("simulating {}", args.file.display()))?;
        for w in &sim.warnings {
            eprintln!("warning: {}: {w}", args.file.display());
        }
        if let Some(e) = &sim.result.ended {
            eprintln!("note: {}: {e}", args.file.display());
        }
        (sim.recorder, sim.result.step_count, sim.result.ended)
    };
    use torsion_core::output::{OutFile, Replace};
    let mut f = OutFile::create(&csv, Replace::Listed)?;
    let target = csv.display().to_string();
    recorder
        .write_csv_to(Bounded { w: &mut f, left: args.max_output, max: args.max_output }, &target)
        .with_context(|| format!("writing {target}"))?;
    f.commit()?;
    torsion_core::output::add_to_manifest(&args.out, &[format!("{name}.csv")])?;
    Ok(Simulated { csv, steps, t_end, ended })
}

/// The subcommand: print what was written.
pub fn main(args: SimulateArgs) -> anyhow::Result<ExitCode> {
    let s = simulate(&args)?;
    match &s.ended {
        None => {
            println!("{}: {} base steps to t = {} s, wrote {}", args.file.display(), s.steps, s.t_end, s.csv.display())
        }
        Some(e) => println!(
            "{}: {} base steps to t = {} s (ended early by '{}'; the stop time was {} s), wrote {}",
            args.file.display(),
            s.steps,
            torsion_core::Num(e.time),
            e.instance,
            s.t_end,
            s.csv.display()
        ),
    }
    Ok(ExitCode::SUCCESS)
}
