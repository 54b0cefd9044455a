//! `torsion design --plant FILE.json --controller IP|MIP|MIPD|PI|PID [options] [--out DIR]`: the
//! speed loop for a plant file (identify's plant.json; `params` alone is enough), designed by
//! [`torsion_experiments::commission::design`], written as `DIR/design.json` (gains, the 001
//! quantities, stability, predicted step metrics), `DIR/system.json` (the closed loop for
//! `torsion simulate`), `DIR/step.svg`, `DIR/bode.svg` and, with `--export-fmu`, the tuned
//! controller as `DIR/controller.fmu`. Every input is checked before any file is written; the
//! files go through [`torsion_core::output`] (an existing file is replaced only when the folder's
//! manifest lists it, the FMU when it is torsion's archive).

use anyhow::Context;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use torsion_experiments::commission::{self, Commissioned, Kind, Options, PlantFile};
use torsion_script::plot::{write_log_x_panels, write_svg, FigureData, Line};

/// Largest plant file read (bytes).
pub const MAX_PLANT_BYTES: u64 = 64 << 20;

/// Arguments of `torsion design`.
#[derive(clap::Args, Debug)]
pub struct DesignArgs {
    /// The plant file (JSON: {"params": {"Jm", "Jl", "Ks", "b", "bm", "bl"}, "uncertainty": {"w", "delta"}}).
    #[arg(long, value_name = "FILE.json")]
    pub plant: PathBuf,
    /// The controller: IP, MIP, MIPD (000, CRA), PI or PID (001, partial pole placement).
    #[arg(long, value_name = "IP|MIP|MIPD|PI|PID")]
    pub controller: String,
    /// ξ* of the placed pole pair (PI, PID).
    #[arg(long, default_value_t = 1.0, value_parser = crate::cli::positive_f64(100.0, ""))]
    pub xi_star: f64,
    /// ω* of the placed pole pair (rad/s; PI, PID); default: the J1 argmax (needs --wp).
    #[arg(long, value_name = "W", value_parser = crate::cli::positive_f64(1e7, "rad/s"))]
    pub omega_star: Option<f64>,
    /// Set-point weight w_p of the proportional part (PI, PID); without --omega-star, ω* = argmax J1 at it.
    #[arg(long, value_name = "WP", value_parser = crate::cli::f64_in(0.0, 1.0, ""))]
    pub wp: Option<f64>,
    /// M_T of J1 (001 eq. 21): a loop whose peak |P_l^cl| reaches it is disqualified.
    #[arg(long, default_value_t = std::f64::consts::SQRT_2, value_parser = crate::cli::positive_f64(1e6, ""))]
    pub mt: f64,
    /// Derivative gain K_d (N.m.s²/rad, PID).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub kd: f64,
    /// Derivative filter time constant τ (s, PID).
    #[arg(long, default_value_t = 1e-3, value_parser = crate::cli::positive_f64(1e3, "s"))]
    pub tau: f64,
    /// Controller sample time (s).
    #[arg(long, default_value_t = 1e-3, value_parser = crate::cli::positive_f64(1.0, "s"))]
    pub ts: f64,
    /// Torque limit ±LIMIT (N.m) of the controller output; default: none.
    #[arg(long, value_name = "N.m", value_parser = crate::cli::positive_f64(1e9, "N.m"))]
    pub limit: Option<f64>,
    /// Discretization method of the controller block (0..=3, see `torsion blocks IP`).
    #[arg(long, value_name = "0..3", value_parser = crate::cli::u64_in(0, 3))]
    pub method: Option<u64>,
    /// Close the loop on an incremental encoder with PPR pulses per revolution.
    #[arg(long, value_name = "PPR", value_parser = crate::cli::u64_in(1, 1_000_000_000))]
    pub encoder: Option<u64>,
    /// Reference speed step (rad/s).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub step: f64,
    /// Also write the tuned controller as an FMI 2.0 Co-Simulation FMU, DIR/controller.fmu.
    #[arg(long)]
    pub export_fmu: bool,
    /// Output folder (created).
    #[arg(long, default_value = "out", value_name = "DIR")]
    pub out: PathBuf,
}

/// The design options of the command line.
pub fn options(a: &DesignArgs) -> anyhow::Result<Options> {
    let mut o = Options::new(a.controller.parse::<Kind>()?);
    o.xi_star = a.xi_star;
    o.omega_star = a.omega_star;
    o.wp = a.wp;
    o.mt = a.mt;
    o.kd = a.kd;
    o.tau = a.tau;
    o.ts = a.ts;
    o.limit = a.limit;
    o.method = a.method.map(|m| m as u32);
    o.encoder = a.encoder.map(|p| p as u32);
    o.step = a.step;
    Ok(o)
}

/// Read and parse a plant file (bounded size; the error names the file and the JSON path).
pub fn read_plant(path: &Path) -> anyhow::Result<PlantFile> {
    let meta = std::fs::metadata(path).with_context(|| format!("--plant {}", path.display()))?;
    if !meta.is_file() {
        anyhow::bail!("--plant {}: not a regular file", path.display());
    }
    if meta.len() > MAX_PLANT_BYTES {
        anyhow::bail!("--plant {}: {} bytes; at most {MAX_PLANT_BYTES}", path.display(), meta.len());
    }
    let text = torsion_core::output::read_text_bounded(path, MAX_PLANT_BYTES)
        .with_context(|| format!("--plant {}", path.display()))?;
    PlantFile::parse(&text).with_context(|| format!("--plant {}", path.display()))
}

/// `x` to 4 significant digits (for a figure's title).
fn round4(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let k = 10f64.powi(3 - x.abs().log10().floor() as i32);
    (x * k).round() / k
}

/// The figures of a design: the predicted step (load speed, with the reference and the 2 % band)
/// and the magnitude plot over a logarithmic frequency axis (written with
/// [`write_log_x_panels`]).
pub fn figures(c: &Commissioned, f: &PlantFile) -> anyhow::Result<Vec<FigureData>> {
    let mut out = Vec::new();
    let Some(pl) = &c.pl else { return Ok(out) };
    if c.stable {
        let (t, y) = pl.step(c.stop_time * c.wa, c.stop_time * c.wa / 2000.0)?;
        let title = match &c.predicted {
            Some(m) => format!(
                "{} loop: predicted load-speed step (rise {} s, settling {} s, overshoot {} %)",
                c.controller,
                torsion_core::fmt_num(round4(m.rise_time)),
                torsion_core::fmt_num(round4(m.settling_time)),
                torsion_core::fmt_num(round4(m.overshoot))
            ),
            None => format!("{} loop: predicted load-speed step", c.controller),
        };
        let (hi, lo) = (1.02 * c.step, 0.98 * c.step);
        let band = Line {
            label: "2 % settling band".into(),
            x: vec![0.0, c.stop_time, c.stop_time, 0.0],
            y: vec![hi, hi, lo, lo],
        };
        out.push(FigureData {
            name: "step".into(),
            title,
            x_label: "time [s]".into(),
            y_label: "load speed [rad/s]".into(),
            lines: vec![
                Line {
                    label: "w_ref (reference)".into(),
                    x: vec![0.0, 0.0, c.stop_time],
                    y: vec![0.0, c.step, c.step],
                },
                band,
                Line {
                    label: "w_l (predicted)".into(),
                    x: t.iter().map(|x| x / c.wa).collect(),
                    y: y.iter().map(|v| v * c.step).collect(),
                },
            ],
        });
    }
    let n = 400;
    let w: Vec<f64> = (0..n).map(|k| c.wa * 10f64.powf(-2.0 + 4.0 * k as f64 / (n - 1) as f64)).collect();
    let db =
        |t: &torsion_design::Tf| -> Vec<f64> { w.iter().map(|x| 20.0 * t.freq(x / c.wa).norm().log10()).collect() };
    let mut lines = vec![Line { label: "|P_l^cl| (reference -> load speed)".into(), x: w.clone(), y: db(pl) }];
    if let Some(t) = &c.t {
        lines.push(Line { label: "|T| (001 eq. 24)".into(), x: w.clone(), y: db(t) });
    }
    if let Some(u) = &f.uncertainty {
        let pts: Vec<(f64, f64)> =
            u.w.iter().zip(&u.delta).filter(|(_, d)| **d > 0.0).map(|(w, d)| (*w, -20.0 * d.log10())).collect();
        if !pts.is_empty() {
            lines.push(Line {
                label: "1/|delta| (robust bound: |T| below it)".into(),
                x: pts.iter().map(|p| p.0).collect(),
                y: pts.iter().map(|p| p.1).collect(),
            });
        }
    }
    out.push(FigureData {
        name: "bode".into(),
        title: format!("{} loop: magnitude", c.controller),
        x_label: "frequency [rad/s]".into(),
        y_label: "magnitude [dB]".into(),
        lines,
    });
    Ok(out)
}

/// The short table printed after a design.
pub fn table(c: &Commissioned) -> String {
    let mut s = String::new();
    let g = &c.gains;
    let _ = writeln!(
        s,
        "{} design for Jm = {}, Jl = {}, Ks = {}, b = {} (q = {:.4}, ω_a = {:.4} rad/s, ω_r = {:.4} rad/s)",
        c.controller, c.plant.jm, c.plant.jl, c.plant.ks, c.plant.b, c.q, c.wa, c.wr
    );
    let _ = writeln!(
        s,
        "  Kp = {:.6e} N.m.s/rad   Ki = {:.6e} N.m/rad   Kd = {:.6e} N.m.s2/rad   Td/tau = {:.6e} s",
        g.kp, g.ki, g.kd, g.td
    );
    if let Some(p) = &c.placement {
        let _ = writeln!(
            s,
            "  ω* = {:.4} rad/s (chosen by {}), ξ* = {}, ω*_max = {:.4} rad/s ({}){}",
            p.w_star,
            p.active_bound,
            p.xi_star,
            p.w_max,
            p.w_max_limit,
            p.w_delta_max.map(|w| format!(", ω_δmax = {w:.4} rad/s")).unwrap_or_default()
        );
        let bound = match p.active_bound {
            "omega_delta_max" => "the robustness bound ω_δmax (001 eq. 24) is active: ω* was capped",
            "J1" => "ω* is the J1 argmax (001 eq. 21); ω_δmax is not active",
            _ => "ω* as given; ω_δmax is not active",
        };
        let _ = writeln!(s, "  {bound}");
        let _ = writeln!(
            s,
            "  J1 = {}, J2 = {:.4}, bandwidth = {} rad/s, peak = {:.4}",
            p.j1.map_or("none (peak >= M_T)".into(), |x| format!("{x:.4} rad/s")),
            p.j2,
            p.bandwidth.map_or("none".into(), |x| format!("{x:.4}")),
            p.peak
        );
    }
    let _ = writeln!(s, "  closed loop: {}", c.stability);
    if let Some(m) = &c.predicted {
        let _ = writeln!(
            s,
            "  predicted {} rad/s step of w_l: rise {:.4} s, settling (2 %) {:.4} s, overshoot {:.2} %",
            c.step, m.rise_time, m.settling_time, m.overshoot
        );
    }
    s
}

/// Design, then write everything (nothing is written when the design fails).
pub fn design(a: &DesignArgs) -> anyhow::Result<(Commissioned, Vec<PathBuf>)> {
    let o = options(a)?;
    let f = read_plant(&a.plant)?;
    let c = commission::design(&f, &o)?;
    let desc = commission::system_desc(&c);
    desc.check().context("the designed system")?;
    let figs = figures(&c, &f)?;
    let fmu_settings = if a.export_fmu {
        let ctrl = desc.instances.iter().find(|i| i.name == "ctrl").context("no controller instance")?;
        let mut s = torsion_fmi::Settings::new();
        for (n, v) in ctrl.params.pairs() {
            s = s.set(n, v);
        }
        Some(s)
    } else {
        None
    };
    use torsion_core::output::{add_to_manifest, check_target, output_dir, write_bytes, Replace};
    output_dir(&a.out).context("--out")?;
    let mut names = vec!["design.json".to_string(), "system.json".to_string()];
    names.extend(figs.iter().map(|f| format!("{}.svg", f.name)));
    for n in &names {
        check_target(&a.out.join(n), Replace::Listed)?;
    }
    if fmu_settings.is_some() {
        check_target(&a.out.join("controller.fmu"), Replace::ListedOrArchive)?;
    }
    let mut written = Vec::new();
    for (n, text) in [("design.json", c.to_json()), ("system.json", desc.to_json())] {
        let p = a.out.join(n);
        write_bytes(&p, Replace::Listed, text.as_bytes())?;
        written.push(p);
    }
    for fig in &figs {
        let p = a.out.join(format!("{}.svg", fig.name));
        if fig.name == "bode" {
            write_log_x_panels(&fig.title, std::slice::from_ref(fig), &p)
        } else {
            write_svg(fig, &p)
        }
        .map_err(anyhow::Error::msg)?;
        written.push(p);
    }
    if let Some(s) = fmu_settings {
        let p = a.out.join("controller.fmu");
        torsion_fmi::export(c.controller.block(), &s, &p)?;
        written.push(p);
    }
    add_to_manifest(&a.out, &names)?;
    Ok((c, written))
}

/// The subcommand: design, write, print the table and the files.
pub fn main(a: DesignArgs) -> anyhow::Result<ExitCode> {
    let (c, written) = design(&a)?;
    let mut text = table(&c);
    for p in written {
        let _ = writeln!(text, "wrote {}", p.display());
    }
    crate::cli::print(&text)?;
    Ok(ExitCode::SUCCESS)
}
