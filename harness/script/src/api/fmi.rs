//! FMU export from scripts: `export_fmu(kind, name)` / `export_fmu(kind, params, name)` (FMI 2.0) /
//! `export_fmu(kind, params, name, fmi)` (`fmi` = 2 or 3: FMI 2.0 or FMI 3.0).
//!
//! Writes `DIR/<script-stem>/<name>.fmu` (the script's output folder only) through
//! [`torsion_fmi::export()`], with the map's numbers baked as start values; a name that is
//! a numeric structural argument of the kind (`n` of `NMassChain`, `latch` of `Encoder`)
//! sets that argument instead, as `torsion export-fmu --set` does. Returns the path.

use super::system::file_stem;
use super::{err, finite, Res};
use crate::context;
use rhai::plugin::*;
use rhai::{Engine, Map};
use torsion_blocks::Arg;
use torsion_fmi::Settings;

/// Export settings from a script map; structural numbers become arguments.
fn settings(kind: &str, params: &Map) -> Res<Settings> {
    let info = torsion_blocks::kinds().iter().find(|k| k.kind == kind);
    let Some(info) = info else {
        let known: Vec<_> = torsion_blocks::kinds().iter().map(|k| k.kind).collect();
        return err(format!("export_fmu: unknown block kind '{kind}'; known kinds: {}", known.join(", ")));
    };
    let mut s = Settings::new();
    for (name, v) in params {
        let x = finite(v, &format!("export_fmu({kind}): {name}"))?;
        s = if info.structural.iter().any(|(n, _)| *n == name.as_str()) {
            s.arg(name.as_str(), Arg::Num(x))
        } else {
            s.set(name.as_str(), x)
        };
    }
    Ok(s)
}

#[export_module]
mod fmi_api {
    use super::*;

    /// Export block `kind` with default parameters as `DIR/<stem>/name.fmu`; returns the path.
    #[rhai_fn(name = "export_fmu", return_raw)]
    pub fn export_fmu_default(kind: &str, name: &str) -> Res<String> {
        export_fmu(kind, Map::new(), name)
    }

    /// Export block `kind` with `params` baked as start values as `DIR/<stem>/name.fmu` (FMI 2.0).
    #[rhai_fn(return_raw)]
    pub fn export_fmu(kind: &str, params: Map, name: &str) -> Res<String> {
        export_fmu_version(kind, params, name, 2)
    }

    /// As `export_fmu(kind, params, name)` for FMI version `fmi`: 2 (FMI 2.0) or 3 (FMI 3.0).
    #[rhai_fn(name = "export_fmu", return_raw)]
    pub fn export_fmu_version(kind: &str, params: Map, name: &str, fmi: i64) -> Res<String> {
        let version = u32::try_from(fmi)
            .map_err(|_| "allowed: 2 (FMI 2.0) or 3 (FMI 3.0)".to_string())
            .and_then(torsion_fmi::FmiVersion::from_number);
        let version = version.or_else(|e| err(format!("export_fmu({kind}): fmi = {fmi}: {e}")))?;
        let name = file_stem(name, "fmu")?;
        let s = settings(kind, &params)?.fmi(version);
        let dir = context::with(|c| c.out_dir.clone());
        torsion_core::output::own_dir(&dir).or_else(|e| err(e.to_string()))?;
        let path = dir.join(format!("{name}.fmu"));
        let what = format!("export_fmu({kind}, '{name}')");
        context::claim_output(&path, &what)?;
        let done = torsion_fmi::export(kind, &s, &path).or_else(|e| err(format!("export_fmu({kind}): {e}")))?;
        let p = done.path.display().to_string();
        context::with(|c| c.outputs.push(p.clone()));
        context::charge_output(std::fs::metadata(&done.path).map_or(0, |m| m.len()), &what)?;
        Ok(p)
    }
}

/// Register `export_fmu` with `e`.
pub fn register(e: &mut Engine) {
    e.register_global_module(exported_module!(fmi_api).into());
}
