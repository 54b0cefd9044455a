//! `torsion` command-line interface. Each subcommand's arguments and body live in
//! its own module of the `torsion` library crate:
//!
//! - `torsion blocks [KIND]` — block kinds with their variable tables ([`torsion::describe_blocks`]);
//!   `torsion blocks --fmu FILE.fmu` — an FMU's variables as torsion imports them ([`torsion::describe_fmu`]);
//! - `torsion demo [--out DIR]` — the built-in demonstration run ([`torsion::demo`]);
//! - `torsion design --plant FILE.json --controller KIND` — a speed loop for a plant file ([`torsion::design_cli`]);
//! - `torsion run [PATH...]` — the rhai experiment scripts ([`torsion::run`]);
//! - `torsion export-fmu KIND` — a block as an FMI 2.0 Co-Simulation FMU ([`torsion::export`]);
//! - `torsion export-ssp FILE.json --out FILE.ssp` — a system as an SSP archive ([`torsion::export_ssp`]);
//! - `torsion codegen FILE.json --out DIR [--only INSTANCE]` — a system (or one controller) as a
//!   no_std Rust crate with a C API ([`torsion::codegen`]);
//! - `torsion simulate FILE.json` — a saved system description ([`torsion::simulate`]);
//! - `torsion identify DATA.csv --input COL --output COL` — the two-mass plant from a record ([`torsion::identify`]);
//! - `torsion sweep` — the parallel q sweep ([`torsion::sweep`]);
//! - `torsion merge DIR... --out DIR` — merge sharded study tables ([`torsion::study`]).

mod heap;

/// The heap counter behind `torsion run --max-memory` (see `heap`).
#[global_allocator]
static HEAP: heap::Counting = heap::Counting;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "torsion", version, about = "Vibration-suppressing speed control of drives with a compliant load")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List block kinds and their variables (all kinds, or one).
    Blocks {
        /// Show only this kind.
        kind: Option<String>,
        /// Show the variables of this FMU file (FMI 2.0 or 3.0 Co-Simulation) instead.
        #[arg(long, value_name = "FILE.fmu", conflicts_with = "kind")]
        fmu: Option<PathBuf>,
    },
    /// Run the demonstration: the 000 test bench at q = 0.2751 under IP control, printed and written as CSV.
    Demo {
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// Design a speed controller (IP, MIP, MIPD, PI, PID) for a plant file and write the loop as files.
    Design(Box<torsion::design_cli::DesignArgs>),
    /// Run rhai experiment scripts, report, plot, and exit non-zero on any failure.
    Run(torsion::run::RunArgs),
    /// Export a block kind as an FMI 2.0 Co-Simulation FMU.
    ExportFmu(torsion::export::ExportArgs),
    /// Export a saved system description (JSON) as an SSP archive (SystemStructure.ssd + FMUs).
    ExportSsp(torsion::export_ssp::ExportSspArgs),
    /// Generate a system description (or one instance of it, --only) as a no_std Rust crate with a C API.
    Codegen(torsion::codegen::CodegenArgs),
    /// Build and run a saved system description (JSON) and write its recording as CSV.
    Simulate(torsion::simulate::SimulateArgs),
    /// Identify the two-mass plant from a measured record (CSV): plant.json, frf.svg and a table.
    Identify(torsion::identify::IdentifyArgs),
    /// Run the parallel q sweep of IP and m-IP bench designs.
    Sweep(torsion::sweep::SweepArgs),
    /// Merge the study tables of sharded runs (`torsion run --shard K/N`) into the unsharded tables.
    Merge(torsion::study::MergeArgs),
}

fn main() -> ExitCode {
    torsion_fmu::isolate::serve_if_host(); // `torsion __torsion-fmu-host`: the host of an isolated FMU
    torsion::cli::install_print_failure_hook();
    torsion_script::set_memory_probe(heap::in_use);
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Blocks { fmu: Some(path), .. } => {
            torsion::describe_fmu(&path).and_then(|text| torsion::cli::print(&text)).map(|()| ExitCode::SUCCESS)
        }
        Command::Blocks { kind, fmu: None } => torsion::describe_blocks(kind.as_deref())
            .and_then(|text| torsion::cli::print(&text))
            .map(|()| ExitCode::SUCCESS),
        Command::Demo { out } => torsion::demo::run(&out)
            .and_then(|report| torsion::cli::print(&report.to_string()))
            .map(|()| ExitCode::SUCCESS),
        Command::Design(args) => torsion::design_cli::main(*args),
        Command::Run(args) => torsion::run::main(args),
        Command::ExportFmu(args) => torsion::export::main(args),
        Command::ExportSsp(args) => torsion::export_ssp::main(args),
        Command::Codegen(args) => torsion::codegen::main(args),
        Command::Simulate(args) => torsion::simulate::main(args),
        Command::Identify(args) => torsion::identify::main(args),
        Command::Sweep(args) => torsion::sweep::main(args),
        Command::Merge(args) => torsion::study::merge_main(args),
    };
    match result {
        Ok(code) => code,
        Err(e) if e.is::<torsion::cli::StdoutClosed>() => ExitCode::SUCCESS,
        Err(e) => {
            use std::io::Write;
            let _ = writeln!(std::io::stderr(), "error: {}", torsion::cli::error_text(&e));
            ExitCode::FAILURE
        }
    }
}
