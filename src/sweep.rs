//! `torsion sweep`: the parallel q sweep of IP and m-IP bench designs, a thin front end on the
//! study machinery ([`torsion_experiments::qsweep`], [`torsion_master::study`]).
//!
//! ```text
//! torsion sweep                                   # 1000 runs, q 0.1..0.9, IP and m-IP, 4 s each
//! torsion sweep --runs 200 --controllers ip --threads 1 --csv out/sweep.csv
//! ```
//! Each run designs the controller for its `q` (000 eqs. 23, 41), simulates the bench experiment
//! (`torsion_experiments::Experiment::desc`: 10 rad/s step, encoder, ±3.84 N·m) and keeps the
//! load-speed step figures (`step_info` against the step). Prints a summary per controller and the
//! wall time; a progress bar on stderr when it is a terminal.

use anyhow::Context;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use torsion_experiments::qsweep::{run, Config};

/// Arguments of `torsion sweep`.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// Total number of runs, split evenly over the controllers.
    #[arg(long, default_value_t = 1000, allow_negative_numbers = true, value_parser = crate::cli::usize_in(1, 100_000))]
    pub runs: usize,
    /// Smallest inertia ratio q = Jm/(Jm + Jl).
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true, value_parser = crate::cli::f64_in(0.01, 0.99, ""))]
    pub q_min: f64,
    /// Largest inertia ratio.
    #[arg(long, default_value_t = 0.9, allow_negative_numbers = true, value_parser = crate::cli::f64_in(0.01, 0.99, ""))]
    pub q_max: f64,
    /// Controllers, comma-separated: ip, mip.
    #[arg(long, value_delimiter = ',', default_value = "ip,mip")]
    pub controllers: Vec<String>,
    /// Simulated time of each run (s).
    #[arg(long, default_value_t = 4.0, allow_negative_numbers = true, value_parser = crate::cli::positive_f64(100.0, "s"))]
    pub t_end: f64,
    /// Worker threads (default: one per core).
    #[arg(long, allow_negative_numbers = true, value_parser = crate::cli::usize_in(1, 256))]
    pub threads: Option<usize>,
    /// Also write every run's figures as CSV to this file.
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

fn controller(name: &str) -> anyhow::Result<&'static str> {
    match name.trim().to_ascii_lowercase().as_str() {
        "ip" => Ok("IP"),
        "mip" | "m-ip" => Ok("MIP"),
        other => anyhow::bail!("unknown controller '{other}' in --controllers; allowed: ip, mip"),
    }
}

/// Run the subcommand: exit 0 when every run succeeded, 1 otherwise (the summary lists failures).
pub fn main(args: SweepArgs) -> anyhow::Result<ExitCode> {
    let ctrls = args.controllers.iter().map(|c| controller(c)).collect::<anyhow::Result<Vec<_>>>()?;
    if let Some(t) = args.threads {
        let max = torsion_master::study::MAX_THREADS;
        anyhow::ensure!((1..=max).contains(&t), "--threads {t}: must be in [1, {max}]");
    }
    crate::cli::check_sweep_args(&args.controllers, args.q_min, args.q_max)?; // docs/reliability.md
    let cfg = Config {
        runs: args.runs,
        q_min: args.q_min,
        q_max: args.q_max,
        ctrls,
        t_end: args.t_end,
        threads: args.threads,
    };
    let pb = indicatif::ProgressBar::new(cfg.runs as u64);
    if !std::io::stderr().is_terminal() {
        pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    pb.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} q sweep [{bar:40}] {pos}/{len} runs, {elapsed_precise} ({eta} left)",
        )
        .expect("the progress template is valid")
        .progress_chars("=> "),
    );
    let sweep = run(&cfg, &|| pb.inc(1));
    pb.finish_and_clear();
    let sweep = sweep.map_err(|e| anyhow::anyhow!("sweep: {e}"))?;
    print!("{}", sweep.summary());
    if let Some(path) = &args.csv {
        use torsion_core::output::{OutFile, Replace};
        let mut f = OutFile::create(path, Replace::Listed).context("--csv")?;
        writeln!(f, "controller,q,overshoot_pct,settling_time_s,peak_torque_nm,at_limit_fraction,final_error,error")?;
        for r in &sweep.runs {
            match &r.outcome {
                Ok(m) => writeln!(
                    f,
                    "{},{},{},{},{},{},{},",
                    r.ctrl, r.q, m.overshoot_pct, m.settling_time, m.peak_torque, m.at_limit, m.final_error
                )?,
                Err(e) => writeln!(f, "{},{},,,,,,\"{}\"", r.ctrl, r.q, e.replace('"', "'"))?,
            }
        }
        f.commit().context("--csv")?;
        let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        torsion_core::output::add_to_manifest(dir, &[name]).context("--csv")?;
        println!("per-run figures written to {}", path.display());
    }
    let failed = sweep.runs.iter().filter(|r| r.outcome.is_err()).count();
    Ok(if failed == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}
