//! `torsion identify DATA.csv --input COL --output COL [--time COL] [--excitation COL] [--out DIR]`:
//! identify the two-mass plant from a measured record ([`torsion_identify`]; method, equations and
//! limits in docs/commissioning.md) and write
//!
//! - `DIR/plant.json` — the plant in the layout of [`torsion_identify::PlantFile`];
//! - `DIR/frf.svg` — measured magnitude and phase, the fitted sampled model and the continuous
//!   nominal plant, the coherence;
//!
//! and print a short table. Bad input (a CSV that is not a uniformly sampled record, NaN, a
//! record too short for the band, no excitation in the band, a fit that does not converge) is one
//! error, and nothing is written. A `plant.json` or `frf.svg` already in `DIR` is replaced only when
//! the folder's manifest lists it (torsion wrote it); the two names are added to the manifest.

use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;
use torsion_identify::{Columns, Identification, Options, Record};
use torsion_script::api::identify::{frf_panels, frf_title};
use torsion_script::plot::render_log_x_panels;

/// Arguments of `torsion identify`.
#[derive(clap::Args, Debug)]
pub struct IdentifyArgs {
    /// The record (CSV with a header row).
    pub data: PathBuf,
    /// Column of the torque command (N.m).
    #[arg(long, value_name = "COL")]
    pub input: String,
    /// Column of the measured motor speed (rad/s).
    #[arg(long, value_name = "COL")]
    pub output: String,
    /// Column of the time (s).
    #[arg(long, value_name = "COL", default_value = "time")]
    pub time: String,
    /// Column of the excitation added to the torque in a closed-loop record (selects S_ey/S_eu).
    #[arg(long, value_name = "COL")]
    pub excitation: Option<String>,
    /// Output folder (created).
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub out: PathBuf,
    /// Welch segment length (a power of two; default: the largest ≤ n/8 in [256, 8192]).
    #[arg(long, value_name = "N", value_parser = crate::cli::usize_in(64, 1 << 20))]
    pub nfft: Option<usize>,
    /// Fitted band LO,HI (rad/s); default: around the picked resonance and antiresonance.
    #[arg(long, value_name = "LO,HI", value_parser = band, allow_negative_numbers = true)]
    pub band: Option<(f64, f64)>,
}

/// `LO,HI` (rad/s): two finite numbers with `0 < LO < HI`.
fn band(s: &str) -> Result<(f64, f64), String> {
    let bad = || format!("'{s}' is not a band LO,HI in rad/s with 0 < LO < HI");
    let (lo, hi) = s.split_once(',').ok_or_else(bad)?;
    let (lo, hi): (f64, f64) = (lo.trim().parse().map_err(|_| bad())?, hi.trim().parse().map_err(|_| bad())?);
    if lo.is_finite() && hi.is_finite() && 0.0 < lo && lo < hi {
        Ok((lo, hi))
    } else {
        Err(bad())
    }
}

/// What `identify` wrote.
#[derive(Debug)]
pub struct Identified {
    /// The identification.
    pub id: Identification,
    /// `DIR/plant.json`.
    pub plant_json: PathBuf,
    /// `DIR/frf.svg`.
    pub frf_svg: PathBuf,
}

/// Read, identify, write `plant.json` and `frf.svg`.
pub fn identify(args: &IdentifyArgs) -> anyhow::Result<Identified> {
    let cols =
        Columns { time: &args.time, input: &args.input, output: &args.output, excitation: args.excitation.as_deref() };
    let record = Record::read_csv(&args.data, &cols)?;
    let id = torsion_identify::identify(&record, &Options { nfft: args.nfft, band: args.band, deadline: None })
        .with_context(|| format!("identifying {}", args.data.display()))?;
    let source = args.data.file_name().map_or_else(|| args.data.display().to_string(), |n| n.to_string_lossy().into());
    let svg = render_log_x_panels(&frf_title(&source, &id), &frf_panels(&id)).map_err(anyhow::Error::msg)?;
    use torsion_core::output::{add_to_manifest, check_target, output_dir, write_bytes, Replace};
    output_dir(&args.out).context("--out")?;
    let (plant_json, frf_svg) = (args.out.join("plant.json"), args.out.join("frf.svg"));
    for p in [&plant_json, &frf_svg] {
        check_target(p, Replace::Listed)?;
    }
    write_bytes(&frf_svg, Replace::Listed, svg.as_bytes())?;
    write_bytes(&plant_json, Replace::Listed, (id.plant.to_json() + "\n").as_bytes())?;
    add_to_manifest(&args.out, &["plant.json".to_string(), "frf.svg".to_string()])?;
    Ok(Identified { id, plant_json, frf_svg })
}

/// The subcommand: print the table and what was written.
pub fn main(args: IdentifyArgs) -> anyhow::Result<ExitCode> {
    let r = identify(&args)?;
    crate::cli::print(&format!(
        "{}wrote {} and {}\n",
        r.id.plant.table(),
        r.plant_json.display(),
        r.frf_svg.display()
    ))?;
    Ok(ExitCode::SUCCESS)
}
