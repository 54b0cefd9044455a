//! `identify(t, u, y)` / `identify(t, u, y, opts)`: the two-mass plant from a record
//! ([`torsion_identify::identify`], docs/commissioning.md), returned as a map with the content of
//! `torsion identify`'s `plant.json`: `kind`, `params` (`Jm`, `Jl`, `Ks`, `b`, `bm`, `bl`), `wr`,
//! `wa`, `q`, `r`, `xi_z`, `fit` (`band`, `residual`, `coherence`, ...), `uncertainty` (`w`,
//! `delta`).
//!
//! `t`, `u`, `y` are arrays of numbers or `Series` (of a run: the values are taken). Options:
//! `excitation` (array or `Series`: the signal added to the torque in a closed-loop record,
//! selecting the `S_ey/S_eu` estimate), `nfft` (Welch segment length), `band` (`[lo, hi]` rad/s),
//! `figure` (a file stem: also write `DIR/<stem>/<figure>.svg`, the frf.svg of `torsion identify`,
//! [`frf_panels`]).

use super::system::{file_stem, Series};
use super::{check_options, err, int, nums, Res};
use crate::context;
use crate::plot::{FigureData, Line};
use rhai::{Array, Dynamic, Engine, Map};
use torsion_identify::{Complex, Identification};

/// The panels of frf.svg: magnitude (dB) and phase (deg) of the measured response, of the fitted
/// sampled model and of the continuous nominal `P1` (001 eq. 8), and the coherence with the fitted
/// band marked, over ω (rad/s). The measured phase is wrapped to within 180° of the fit's (its
/// noise at low coherence would otherwise unwrap into whole turns).
pub fn frf_panels(id: &Identification) -> Vec<FigureData> {
    let w = &id.frf.w;
    let db = |g: &[Complex<f64>]| g.iter().map(|z| 20.0 * z.norm().log10()).collect::<Vec<_>>();
    let unwrap = |g: &[Complex<f64>]| {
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
    let fit_phase = unwrap(&id.model);
    let measured_phase: Vec<f64> = id
        .frf
        .g
        .iter()
        .zip(&fit_phase)
        .map(|(z, f)| {
            let p = z.arg().to_degrees();
            p - 360.0 * ((p - f) / 360.0).round()
        })
        .collect();
    // at most about 4000 points per line (a 2^20-sample segment has 524 287 bins)
    let step = w.len().div_ceil(4000);
    let thin = |v: Vec<f64>| v.into_iter().step_by(step).collect::<Vec<_>>();
    let line = |label: &str, y: Vec<f64>| Line { label: label.into(), x: thin(w.clone()), y: thin(y) };
    let panel = |y_label: &str, lines: Vec<Line>| FigureData {
        name: "frf".into(),
        title: String::new(),
        x_label: "frequency [rad/s]".into(),
        y_label: y_label.into(),
        lines,
    };
    let [lo, hi] = id.plant.fit.band;
    vec![
        panel(
            "magnitude [dB re 1 rad/s/N.m]",
            vec![
                line("measured", db(&id.frf.g)),
                line("fit (sampled model)", db(&id.model)),
                line("nominal P1 (001 eq. 8)", db(&nominal)),
            ],
        ),
        panel(
            "phase [deg]",
            vec![
                line("measured", measured_phase),
                line("fit (sampled model)", fit_phase),
                line("nominal P1 (001 eq. 8)", unwrap(&nominal)),
            ],
        ),
        panel(
            "coherence [1]",
            vec![
                line("coherence", id.frf.coherence.clone()),
                Line { label: "fitted band".into(), x: vec![lo, lo, hi, hi], y: vec![0.0, 1.0, 1.0, 0.0] },
            ],
        ),
    ]
}

/// The title of frf.svg for a record named `source`.
pub fn frf_title(source: &str, id: &Identification) -> String {
    format!(
        "{source}: {} response, fit over {}–{} rad/s",
        if id.frf.estimator == torsion_identify::Estimator::H1 { "open-loop H1" } else { "closed-loop S_ey/S_eu" },
        torsion_core::fmt_num(id.plant.fit.band[0]),
        torsion_core::fmt_num(id.plant.fit.band[1])
    )
}

fn values(d: &Dynamic, what: &str) -> Res<Vec<f64>> {
    if let Some(s) = d.read_lock::<Series>() {
        return Ok(s.y.as_ref().clone());
    }
    nums(d, what)
}

/// JSON to a script value (objects to maps, arrays to arrays).
fn to_dynamic(v: &serde_json::Value) -> Dynamic {
    use serde_json::Value;
    match v {
        Value::Null => Dynamic::UNIT,
        Value::Bool(b) => Dynamic::from_bool(*b),
        Value::Number(n) => match n.as_i64() {
            Some(i) => Dynamic::from_int(i),
            None => Dynamic::from_float(n.as_f64().unwrap_or(f64::NAN)),
        },
        Value::String(s) => Dynamic::from(s.clone()),
        Value::Array(a) => Dynamic::from_array(a.iter().map(to_dynamic).collect::<Array>()),
        Value::Object(o) => {
            Dynamic::from_map(o.iter().map(|(k, v)| (k.as_str().into(), to_dynamic(v))).collect::<Map>())
        }
    }
}

fn identify(t: &Dynamic, u: &Dynamic, y: &Dynamic, opts: &Map) -> Res<Map> {
    const WHAT: &str = "identify()";
    check_options(opts, WHAT, &["excitation", "nfft", "band", "figure"])?;
    let figure = match opts.get("figure") {
        None => None,
        Some(d) => match d.clone().into_string() {
            Ok(name) => Some(file_stem(&name, "identify(): option 'figure'")?),
            Err(t) => return err(format!("identify(): option 'figure' must be a file stem (string), got {t}")),
        },
    };
    let (t, u, y) = (values(t, "identify(): t")?, values(u, "identify(): u")?, values(y, "identify(): y")?);
    let e = opts.get("excitation").map(|d| values(d, "identify(): option 'excitation'")).transpose()?;
    let nfft = match opts.get("nfft") {
        None => None,
        Some(d) => {
            let n = int(d, "identify(): option 'nfft'")?;
            if !(64..=1 << 20).contains(&n) {
                return err(format!(
                    "identify(): option 'nfft' = {n} is out of range; allowed: a power of two in [64, 1048576]"
                ));
            }
            Some(n as usize)
        }
    };
    let band = match opts.get("band") {
        None => None,
        Some(d) => match nums(d, "identify(): option 'band'")?.as_slice() {
            [lo, hi] => Some((*lo, *hi)),
            b => return err(format!("identify(): option 'band' must be [lo, hi] (rad/s), got {} numbers", b.len())),
        },
    };
    let rec = torsion_identify::Record::new(&t, u, y, e).or_else(|x| err(format!("{WHAT}: {x}")))?;
    // the script's time limit holds inside the spectra too (the engine's hook does not see them)
    let (deadline, timeout) = context::with(|c| (c.deadline, c.limits.timeout));
    let id = torsion_identify::identify(&rec, &torsion_identify::Options { nfft, band, deadline }).or_else(|x| {
        err(match x {
            torsion_identify::IdentifyError::TimeLimit { .. } => {
                format!("{WHAT}: {x}; {}", context::timeout_message(timeout))
            }
            x => format!("{WHAT}: {x}"),
        })
    })?;
    if let Some(name) = figure {
        let svg = crate::plot::render_log_x_panels(&frf_title("identify()", &id), &frf_panels(&id)).or_else(err)?;
        super::report::save_svg(&name, &svg)?;
    }
    let json = serde_json::to_value(&id.plant).or_else(|x| err(format!("{WHAT}: {x}")))?;
    match to_dynamic(&json).try_cast::<Map>() {
        Some(m) => Ok(m),
        None => err(format!("{WHAT}: the result is not a map")),
    }
}

/// Register `identify`.
pub fn register(e: &mut Engine) {
    e.register_fn("identify", |t: Dynamic, u: Dynamic, y: Dynamic| identify(&t, &u, &y, &Map::new()));
    e.register_fn("identify", |t: Dynamic, u: Dynamic, y: Dynamic, opts: Map| identify(&t, &u, &y, &opts));
}

#[cfg(test)]
mod tests {
    use crate::api::{engine, EngineLimits};

    #[test]
    fn identify_errors_name_the_call_and_the_cause() {
        // a record with no resonance (y = u, a pure gain) is rejected with the identification's
        // message; the content of a successful call is checked against plant.json in
        // tests/identify_cli.rs
        let e = engine(&EngineLimits::default());
        let r = e.eval::<rhai::Map>(
            "let t = []; let u = []; let s = 12345;
             for k in 0..4096 { t.push(k * 0.001); s = (s * 1103515245 + 12345) % 2147483648; u.push(if (s / 65536) % 2 == 0 { 1.0 } else { -1.0 }); }
             identify(t, u, u)",
        );
        let msg = r.unwrap_err().to_string();
        assert!(msg.contains("identify(): no resonance"), "{msg}");
        let r = e.eval::<rhai::Map>("identify([0.0, 0.001], [1.0, 2.0], [1.0, 2.0], #{ nfft: 3 })");
        assert!(r.unwrap_err().to_string().contains("option 'nfft' = 3 is out of range"));
        let r = e.eval::<rhai::Map>("identify([0.0], [1.0], [1.0], #{ bandwidth: 3 })");
        assert!(r.unwrap_err().to_string().contains("unknown option 'bandwidth'"));
    }
}
