//! `identify(t, u, y)` / `identify(t, u, y, opts)`: the two-mass plant from a record
//! ([`torsion_identify::identify`], docs/commissioning.md), returned as a map with the content of
//! `torsion identify`'s `plant.json`: `kind`, `params` (`Jm`, `Jl`, `Ks`, `b`, `bm`, `bl`), `wr`,
//! `wa`, `q`, `r`, `xi_z`, `fit` (`band`, `residual`, `coherence`, ...), `uncertainty` (`w`,
//! `delta`).
//!
//! `t`, `u`, `y` are arrays of numbers or `Series` (of a run: the values are taken). Options:
//! `excitation` (array or `Series`: the signal added to the torque in a closed-loop record,
//! selecting the `S_ey/S_eu` estimate), `nfft` (Welch segment length), `band` (`[lo, hi]` rad/s).

use super::system::Series;
use super::{check_options, err, int, nums, Res};
use rhai::{Array, Dynamic, Engine, Map};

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
    check_options(opts, WHAT, &["excitation", "nfft", "band"])?;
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
    let id = torsion_identify::identify(&rec, &torsion_identify::Options { nfft, band })
        .or_else(|x| err(format!("{WHAT}: {x}")))?;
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
