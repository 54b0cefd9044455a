//! `torsion` command-line interface.
//!
//! - `torsion blocks [KIND]` lists the block kinds with their variable tables;
//! - `torsion demo [--out DIR]` runs the built-in demonstration (see [`torsion::demo`]).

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
    },
    /// Run the demonstration: the 000 test bench at q = 0.2751 under IP control, printed and written as CSV.
    Demo {
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Blocks { kind } => torsion::describe_blocks(kind.as_deref()).map(|text| print!("{text}")),
        Command::Demo { out } => torsion::demo::run(&out).map(|report| print!("{report}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
