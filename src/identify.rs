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
//! error, and nothing is written.

use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;
use torsion_identify::{Columns, Complex, Identification, Options, Record};
use torsion_script::plot::{FigureData, Line};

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

/// The panels of `frf.svg`: magnitude (dB), phase (deg), coherence over ω (rad/s).
pub fn frf_panels(id: &Identification) -> Vec<FigureData> {
    let w = &id.frf.w;
    let db = |g: &[Complex<f64>]| g.iter().map(|z| 20.0 * z.norm().log10()).collect::<Vec<_>>();
    let deg = |g: &[Complex<f64>]| {
        let mut out: Vec<f64> = Vec::with_capacity(g.len());
        for z in g {
            let mut p = z.arg().to_degrees();
            if let Some(prev) = out.last() {
                p -= 360.0 * ((p - prev) / 360.0).round();
            }
            out.push(p);
        }
        out
    };
    let nominal: Vec<Complex<f64>> = w.iter().map(|&x| id.plant.params.continuous(x)).collect();
    // at most about 4000 points per line (a 2^20-sample segment has 524 287 bins)
    let step = w.len().div_ceil(4000);
    let thin = |v: Vec<f64>| v.into_iter().step_by(step).collect::<Vec<_>>();
    let line = |label: &str, y: Vec<f64>| Line { label: label.into(), x: thin(w.clone()), y: thin(y) };
    let x_label = "frequency [rad/s]".to_string();
    vec![
        FigureData {
            name: "frf".into(),
            title: String::new(),
            x_label: x_label.clone(),
            y_label: "magnitude [dB re 1 rad/s/N.m]".into(),
            lines: vec![
                line("measured", db(&id.frf.g)),
                line("fit (sampled model)", db(&id.model)),
                line("nominal P1 (001 eq. 8)", db(&nominal)),
            ],
        },
        FigureData {
            name: "frf".into(),
            title: String::new(),
            x_label: x_label.clone(),
            y_label: "phase [deg]".into(),
            lines: vec![
                line("measured", deg(&id.frf.g)),
                line("fit (sampled model)", deg(&id.model)),
                line("nominal P1 (001 eq. 8)", deg(&nominal)),
            ],
        },
        FigureData {
            name: "frf".into(),
            title: String::new(),
            x_label,
            y_label: "coherence [1]".into(),
            lines: vec![line("coherence", id.frf.coherence.clone())],
        },
    ]
}

/// Read, identify, write `plant.json` and `frf.svg`.
pub fn identify(args: &IdentifyArgs) -> anyhow::Result<Identified> {
    let cols =
        Columns { time: &args.time, input: &args.input, output: &args.output, excitation: args.excitation.as_deref() };
    let record = Record::read_csv(&args.data, &cols)?;
    let id = torsion_identify::identify(&record, &Options { nfft: args.nfft, band: args.band })
        .with_context(|| format!("identifying {}", args.data.display()))?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let frf_svg = args.out.join("frf.svg");
    let title = format!(
        "{}: {} response, fit over {}–{} rad/s",
        args.data.display(),
        if args.excitation.is_some() { "closed-loop S_ey/S_eu" } else { "H1" },
        torsion_core::fmt_num(id.plant.fit.band[0]),
        torsion_core::fmt_num(id.plant.fit.band[1])
    );
    torsion_script::plot::write_log_x_panels(&title, &frf_panels(&id), &frf_svg).map_err(anyhow::Error::msg)?;
    let plant_json = args.out.join("plant.json");
    std::fs::write(&plant_json, id.plant.to_json() + "\n")
        .with_context(|| format!("writing {}", plant_json.display()))?;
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
