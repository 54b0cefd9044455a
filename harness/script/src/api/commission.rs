//! `design(plant, controller[, opts])`: the one-command design of `torsion design` for scripts
//! ([`torsion_experiments::commission`]). `plant` is a map like plant.json (`#{ params: #{ Jm, Jl,
//! Ks, b, bm, bl }, uncertainty: #{ w: [...], delta: [...] } }`; other keys are ignored),
//! `controller` one of `"IP"`, `"MIP"`, `"MIPD"`, `"PI"`, `"PID"`, `opts` a map of `xi_star`,
//! `omega_star`, `wp`, `mt`, `kd`, `tau`, `ts`, `limit`, `method`, `encoder`, `step` (the
//! command line's options, same units and defaults). The result is design.json as a map
//! (`()` for JSON `null`).
//!
//! `design_system(plant, controller[, opts])`: the same design's closed loop as a `System` — the
//! description `torsion design` writes as system.json (`ref` → `ctrl` → `plant`, `enc` with
//! `encoder`; recorded `w_ref`, `w_m`, `w_l`, `tau`, `w_meas`), to run, edit (e.g. set the plant to
//! other parameters: the tuned controller on another machine) or save.

use super::system::System;
use super::{err, Res};
use rhai::plugin::*;
use rhai::{Array, Dynamic, Engine, Map};
use serde_json::Value;
use torsion_experiments::commission::{self, Kind, Options, PlantFile};

/// A script value as JSON (numbers as floats; a value JSON has no form for is an error).
fn to_json(v: &Dynamic, path: &str) -> Res<Value> {
    if v.is_unit() {
        return Ok(Value::Null);
    }
    if let Ok(x) = v.as_float() {
        return Ok(serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number));
    }
    if let Ok(i) = v.as_int() {
        return Ok(Value::from(i));
    }
    if let Ok(b) = v.as_bool() {
        return Ok(Value::Bool(b));
    }
    if v.is_string() {
        return Ok(Value::String(v.clone().into_string().unwrap_or_default()));
    }
    if v.is_array() {
        let a = v.clone().into_array().unwrap_or_default();
        return a
            .iter()
            .enumerate()
            .map(|(i, x)| to_json(x, &format!("{path}[{i}]")))
            .collect::<Res<Vec<_>>>()
            .map(Value::Array);
    }
    if let Some(m) = v.read_lock::<Map>() {
        let mut o = serde_json::Map::new();
        for (k, x) in m.iter() {
            o.insert(k.to_string(), to_json(x, &format!("{path}.{k}"))?);
        }
        return Ok(Value::Object(o));
    }
    err(format!("design(): plant {path}: a {} is not a number, string, array or map", v.type_name()))
}

/// JSON as a script value (`null` → `()`, integers → int, other numbers → float).
fn from_json(v: &Value) -> Dynamic {
    match v {
        Value::Null => Dynamic::UNIT,
        Value::Bool(b) => (*b).into(),
        Value::Number(n) => match n.as_i64() {
            Some(i) if n.is_i64() => i.into(),
            _ => n.as_f64().unwrap_or(f64::NAN).into(),
        },
        Value::String(s) => s.clone().into(),
        Value::Array(a) => a.iter().map(from_json).collect::<Array>().into(),
        Value::Object(o) => o.iter().map(|(k, x)| (k.as_str().into(), from_json(x))).collect::<Map>().into(),
    }
}

fn num(m: &Map, key: &str) -> Res<Option<f64>> {
    match m.get(key) {
        None => Ok(None),
        Some(v) if v.is_unit() => Ok(None),
        Some(v) => match v.as_float().or_else(|_| v.as_int().map(|i| i as f64)) {
            Ok(x) if x.is_finite() => Ok(Some(x)),
            _ => err(format!("design(): opts.{key}: {v} is not a finite number")),
        },
    }
}

fn count(m: &Map, key: &str, hi: f64) -> Res<Option<u32>> {
    match num(m, key)? {
        None => Ok(None),
        Some(x) if x.fract() == 0.0 && (0.0..=hi).contains(&x) => Ok(Some(x as u32)),
        Some(x) => err(format!("design(): opts.{key}: {x} is not an integer in [0, {hi}]")),
    }
}

const KEYS: [&str; 11] = ["xi_star", "omega_star", "wp", "mt", "kd", "tau", "ts", "limit", "method", "encoder", "step"];

fn options(controller: &str, m: &Map) -> Res<Options> {
    if let Some(k) = m.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return err(format!("design(): opts.{k} is unknown; known: {}", KEYS.join(", ")));
    }
    let kind: Kind = controller.parse().or_else(|e| err(format!("design(): {e}")))?;
    let mut o = Options::new(kind);
    o.xi_star = num(m, "xi_star")?.unwrap_or(o.xi_star);
    o.omega_star = num(m, "omega_star")?;
    o.wp = num(m, "wp")?;
    o.mt = num(m, "mt")?.unwrap_or(o.mt);
    o.kd = num(m, "kd")?.unwrap_or(o.kd);
    o.tau = num(m, "tau")?.unwrap_or(o.tau);
    o.ts = num(m, "ts")?.unwrap_or(o.ts);
    o.limit = num(m, "limit")?;
    o.method = count(m, "method", 3.0)?;
    o.encoder = count(m, "encoder", 1e9)?;
    o.step = num(m, "step")?.unwrap_or(o.step);
    Ok(o)
}

/// The design of `controller` for the plant map with the options map.
fn commissioned(plant: Map, controller: &str, opts: &Map) -> Res<commission::Commissioned> {
    let o = options(controller, opts)?;
    let f = PlantFile::from_value(&to_json(&plant.into(), "")?).or_else(|e| err(format!("design(): {e}")))?;
    commission::design(&f, &o).or_else(|e| err(format!("design(): {e}")))
}

/// `design(plant, controller[, opts])`, `design_system(...)` (module doc).
#[export_module]
pub mod commission_api {
    use super::*;

    /// The design of `controller` for `plant` with `opts` (module doc).
    #[rhai_fn(name = "design", return_raw)]
    pub fn design_with(plant: Map, controller: &str, opts: Map) -> Res<Map> {
        let c = commissioned(plant, controller, &opts)?;
        let v = serde_json::to_value(&c).or_else(|e| err(format!("design(): {e}")))?;
        Ok(from_json(&v).try_cast::<Map>().unwrap_or_default())
    }
    /// `design(plant, controller)` with the default options.
    #[rhai_fn(name = "design", return_raw)]
    pub fn design_default(plant: Map, controller: &str) -> Res<Map> {
        design_with(plant, controller, Map::new())
    }
    /// The closed loop of `design(plant, controller, opts)` as a `System` (module doc).
    #[rhai_fn(name = "design_system", return_raw)]
    pub fn design_system_with(plant: Map, controller: &str, opts: Map) -> Res<System> {
        let c = commissioned(plant, controller, &opts)?;
        System::from_desc(commission::system_desc(&c)).or_else(|e| err(format!("design_system(): {e}")))
    }
    /// `design_system(plant, controller)` with the default options.
    #[rhai_fn(name = "design_system", return_raw)]
    pub fn design_system_default(plant: Map, controller: &str) -> Res<System> {
        design_system_with(plant, controller, Map::new())
    }
}

/// Register `design(...)` with `e`.
pub fn register(e: &mut Engine) {
    e.register_global_module(exported_module!(commission_api).into());
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(script: &str) -> Result<Map, String> {
        let mut e = Engine::new();
        register(&mut e);
        e.eval::<Map>(script).map_err(|x| x.to_string())
    }

    #[test]
    fn a_script_gets_design_json_as_a_map() {
        // The same design as `torsion design` (001 Sec. 4 plant): the map is design.json's content.
        let m = eval(r#"design(#{ params: #{ Jm: 1.0, Jl: 8.0, Ks: 8.0, b: 0.08 }, fit: #{} }, "PI", #{ wp: 1 })"#)
            .unwrap();
        let f = PlantFile::from_value(&serde_json::json!({"params": {"Jm": 1.0, "Jl": 8.0, "Ks": 8.0, "b": 0.08}}))
            .unwrap();
        let mut o = Options::new(Kind::Pi);
        o.wp = Some(1.0);
        let c = commission::design(&f, &o).unwrap();
        let g = m["gains"].clone().cast::<Map>();
        assert_eq!(g["kp"].as_float().unwrap(), c.gains.kp);
        assert_eq!(m["controller"].clone().into_string().unwrap(), "PI");
        assert_eq!(m["active_bound"].clone().into_string().unwrap(), "J1");
        assert!(m["limit"].is_unit());
        let m = eval(r#"design(#{ params: #{ Jm: 0.00218693, Jl: 0.0057613, Ks: 0.6126 } }, "IP")"#).unwrap();
        assert!(m["stable"].as_bool().unwrap());
    }

    #[test]
    fn design_system_is_the_system_json_of_the_same_design() {
        // The script's System of design_system is commission::system_desc of the same design.
        let e = crate::api::engine(&crate::api::EngineLimits::default());
        let plant = r#"#{ params: #{ Jm: 0.00218693, Jl: 0.0057613, Ks: 0.6126, b: 0.0012 } }"#;
        let sys =
            e.eval::<System>(&format!(r#"design_system({plant}, "MIP", #{{ encoder: 8000, limit: 3.84 }})"#)).unwrap();
        let f = PlantFile::from_value(
            &serde_json::json!({"params": {"Jm": 0.00218693, "Jl": 0.0057613, "Ks": 0.6126, "b": 0.0012}}),
        )
        .unwrap();
        let mut o = Options::new(Kind::Mip);
        (o.encoder, o.limit) = (Some(8000), Some(3.84));
        assert_eq!(sys.desc, commission::system_desc(&commission::design(&f, &o).unwrap()));
        let kp = e.eval::<f64>(&format!(r#"design_system({plant}, "PI", #{{ wp: 1 }}).get("ctrl.Kp")"#)).unwrap();
        let m = e.eval::<Map>(&format!(r#"design({plant}, "PI", #{{ wp: 1 }})"#)).unwrap();
        assert_eq!(kp, m["gains"].clone().cast::<Map>()["kp"].as_float().unwrap());
        let msg = e.eval::<System>(&format!(r#"design_system({plant}, "PI")"#)).unwrap_err().to_string();
        assert!(msg.contains("PI needs a way to choose"), "{msg}");
    }

    #[test]
    fn bad_maps_name_the_key() {
        let e = eval(r#"design(#{ params: #{ Jl: 8.0, Ks: 8.0 } }, "IP")"#).unwrap_err();
        assert!(e.contains("params.Jm: missing"), "{e}");
        let e = eval(r#"design(#{ params: #{ Jm: 1.0, Jl: 8.0, Ks: 8.0 } }, "IP", #{ omega: 3 })"#).unwrap_err();
        assert!(e.contains("opts.omega is unknown"), "{e}");
        let e = eval(r#"design(#{ params: #{ Jm: 1.0, Jl: 8.0, Ks: 8.0 } }, "XY")"#).unwrap_err();
        assert!(e.contains("--controller: 'XY' is unknown"), "{e}");
    }
}
