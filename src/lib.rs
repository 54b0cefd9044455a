//! # torsion
//!
//! Vibration-suppressing speed control of electrical drives with a compliant
//! load: blocks behind one FMI-style interface ([`core`], [`blocks`]), a
//! fixed-step co-simulation master ([`harness`]) and the design math of the two
//! source papers ([`design`]). This crate re-exports them and holds the CLI's
//! library side.
#![forbid(unsafe_code)]

pub use torsion_blocks as blocks;
pub use torsion_core as core;
pub use torsion_design as design;
pub use torsion_fmu as fmu;
pub use torsion_master as harness;

pub mod cli;
pub mod codegen;
pub mod demo;
/// `torsion design` (file `design.rs`; `design` is the re-exported design crate).
#[path = "design.rs"]
pub mod design_cli;
pub mod export;
pub mod export_ssp;
pub mod identify;
pub mod run;
pub mod simulate;
pub mod study;
pub mod sweep;

use std::fmt::Write;
use torsion_core::Causality;

/// Text listing of the block kinds (all, or the one named) with their variable tables.
pub fn describe_blocks(only: Option<&str>) -> anyhow::Result<String> {
    let mut out = String::new();
    let kinds = torsion_blocks::kinds();
    if let Some(k) = only {
        if !kinds.iter().any(|i| i.kind == k) {
            let known: Vec<_> = kinds.iter().map(|i| i.kind).collect();
            anyhow::bail!("unknown block kind '{k}'; known kinds: {}", known.join(", "));
        }
    }
    for info in kinds.iter().filter(|i| only.is_none_or(|k| k == i.kind)) {
        writeln!(out, "{} — {}", info.kind, info.summary)?;
        for (name, what) in info.structural {
            writeln!(out, "    structural argument {name}: {what}")?;
        }
        let block = match torsion_blocks::create(info.kind, &default_args(info)) {
            Ok(b) => b,
            Err(e) => {
                writeln!(out, "    (needs structural arguments: {e})")?;
                continue;
            }
        };
        write_table(&mut out, block.spec())?;
        writeln!(out)?;
    }
    Ok(out)
}

/// Structural arguments that make a listing possible for kinds that require some.
fn default_args(info: &torsion_blocks::KindInfo) -> torsion_blocks::Args {
    let mut args = torsion_blocks::Args::new();
    if info.structural.iter().any(|(n, _)| *n == "table") {
        args.insert("table".into(), torsion_blocks::Arg::Table(vec![(0.0, 0.0), (1.0, 1.0)]));
    }
    args
}

/// The variable table of a spec, one row per variable (the format of `torsion blocks`).
fn write_table(out: &mut String, spec: &torsion_core::BlockSpec) -> std::fmt::Result {
    writeln!(
        out,
        "    {:>3}  {:<12} {:<10} {:<11} {:<8} {:<10} {:>10}  range / depends on",
        "vr", "name", "causality", "variability", "type", "unit", "start"
    )?;
    for (vr, v) in spec.vars.iter().enumerate() {
        let deps = if v.causality == Causality::Output {
            if v.depends_on.is_empty() {
                "state only".to_string()
            } else {
                let names: Vec<_> = v.depends_on.iter().map(|&d| spec.vars[d as usize].name.as_ref()).collect();
                format!("feedthrough from {}", names.join(", "))
            }
        } else if v.causality == Causality::Parameter {
            v.range_text()
        } else {
            String::new()
        };
        writeln!(
            out,
            "    {vr:>3}  {:<12} {:<10} {:<11} {:<8} {:<10} {:>10}  {deps}",
            v.name,
            format!("{:?}", v.causality),
            format!("{:?}", v.variability),
            format!("{:?}", v.ty),
            v.unit,
            v.start
        )?;
    }
    Ok(())
}

/// Text listing of an FMU's variables as torsion imports them (`torsion blocks --fmu FILE`):
/// the native-kind table (torsion's value references; the FMU's own value
/// reference is given after each row's name in the second table), then the
/// variables that cannot be used.
pub fn describe_fmu(path: &std::path::Path) -> anyhow::Result<String> {
    let fmu = match torsion_fmu::Fmu::open(path) {
        Err(torsion_fmu::FmuError::ModelExchangeOnly { .. }) => {
            torsion_fmu::Fmu::open_as(path, torsion_fmu::InterfaceKind::ModelExchange)?
        }
        r => r?,
    };
    let d = fmu.description();
    let spec = fmu.spec();
    let mut out = String::new();
    let used = if d.has_cs { "Co-Simulation" } else { "Model Exchange" };
    writeln!(out, "{} — {} (FMI {} {used}, {})", spec.kind, spec.description, d.version.label(), path.display())?;
    let mut offers: Vec<String> = Vec::new();
    if d.has_cs {
        offers.push("co-simulation".into());
    }
    if let Some(me) = &d.me {
        offers.push(format!(
            "model-exchange ({} continuous states, {} event indicators)",
            me.states.len(),
            me.event_indicators
        ));
    }
    writeln!(out, "    interfaces: {}", offers.join(", "))?;
    let cs = &d.cs;
    writeln!(
        out,
        "    variable step: {}; FMU state: {}; serializable: {}; once per process: {}{}",
        cs.can_handle_variable_step,
        cs.can_get_and_set_state,
        cs.can_serialize_state,
        cs.only_once_per_process,
        fmu.sample_time().map(|t| format!("; step size {t} s")).unwrap_or_default()
    )?;
    write_table(&mut out, spec)?;
    let map: Vec<String> =
        spec.vars.iter().zip(fmu.var_map()).map(|(v, m)| format!("{}={}", v.name, m.fmi_vr)).collect();
    writeln!(out, "    FMU value references: {}", map.join(", "))?;
    for (name, causality, why) in fmu.unsupported() {
        writeln!(out, "    not usable: {name} ({causality}): {why}")?;
    }
    writeln!(out)?;
    Ok(out)
}
