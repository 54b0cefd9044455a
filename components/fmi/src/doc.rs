//! `documentation/index.html`: the block's equations and its variable table.
//!
//! The equations are the module documentation (`//!` lines) of the block's
//! source file in `components/blocks/src/`, embedded at compile time, so the FMU
//! documents exactly the code it runs. Kinds without a known source file get the
//! one-line summary and the variable table only.
#![forbid(unsafe_code)]

use crate::model::xml_escape;
use torsion_core::{BlockSpec, Causality};

macro_rules! src {
    ($p:literal) => {
        include_str!(concat!("../../blocks/src/", $p))
    };
}

/// Source text of the file implementing `kind`, if known.
fn source_of(kind: &str) -> Option<(&'static str, &'static str)> {
    Some(match kind {
        "Inertia" => ("mech/inertia.rs", src!("mech/inertia.rs")),
        "Shaft" => ("mech/shaft.rs", src!("mech/shaft.rs")),
        "Backlash" => ("mech/backlash.rs", src!("mech/backlash.rs")),
        "Friction" => ("mech/friction.rs", src!("mech/friction.rs")),
        "TwoMass" => ("plant/two_mass.rs", src!("plant/two_mass.rs")),
        "NMassChain" => ("plant/chain.rs", src!("plant/chain.rs")),
        "Encoder" => ("signal/encoder.rs", src!("signal/encoder.rs")),
        "Quantizer" => ("signal/quantizer.rs", src!("signal/quantizer.rs")),
        "Saturation" => ("signal/saturation.rs", src!("signal/saturation.rs")),
        "Constant" | "Step" | "Ramp" | "Sine" => ("signal/sources.rs", src!("signal/sources.rs")),
        "Table" => ("signal/table.rs", src!("signal/table.rs")),
        "Prbs" => ("signal/prbs.rs", src!("signal/prbs.rs")),
        "Chirp" => ("signal/chirp.rs", src!("signal/chirp.rs")),
        "Noise" => ("signal/noise.rs", src!("signal/noise.rs")),
        "Sum" => ("signal/sum.rs", src!("signal/sum.rs")),
        "Gain" => ("signal/gain.rs", src!("signal/gain.rs")),
        "IP" | "MIP" | "MIPD" => ("control/ipd.rs", src!("control/ipd.rs")),
        "PI2DoF" | "PID2DoF" => ("control/pid2dof.rs", src!("control/pid2dof.rs")),
        _ => return None,
    })
}

/// The `//!` module documentation of a Rust source file, as plain text.
pub fn module_doc(source: &str) -> String {
    let mut out = String::new();
    for line in source.lines() {
        let t = line.trim_start();
        if let Some(rest) = t.strip_prefix("//!") {
            out.push_str(rest.strip_prefix(' ').unwrap_or(rest));
            out.push('\n');
        } else if !t.is_empty() {
            break;
        }
    }
    out
}

/// The page for `spec`; `summary` is the registry's one-line description.
pub fn index_html(
    fmi: crate::slave::FmiVersion,
    spec: &BlockSpec,
    summary: &str,
    values: &[f64],
    guid: &str,
) -> String {
    let kind = xml_escape(&spec.kind);
    let mut h = format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{kind} (torsion FMU)</title></head><body>\n\
         <h1>{kind}</h1>\n<p>{}</p>\n<p>FMI {} Co-Simulation FMU exported by {}; {} <code>{}</code>. \
         Value references are the block's variable indices{}; all times in s, all units SI.</p>\n",
        xml_escape(summary),
        fmi.label(),
        xml_escape(crate::config::GENERATOR),
        if fmi == crate::slave::FmiVersion::Fmi2 { "GUID" } else { "instantiationToken" },
        xml_escape(guid),
        if fmi == crate::slave::FmiVersion::Fmi2 {
            String::new()
        } else {
            format!(
                " (an array takes the value reference of its first element; <code>time</code> has {})",
                spec.vars.len()
            )
        }
    );
    match source_of(&spec.kind) {
        Some((file, text)) => {
            h.push_str(&format!(
                "<h2>Equations and method</h2>\n<p>Module documentation of <code>components/blocks/src/{file}</code>:</p>\n<pre>{}</pre>\n",
                xml_escape(&module_doc(text)).replace("&#10;", "\n")
            ));
        }
        None => h.push_str("<p>(No module documentation is embedded for this kind.)</p>\n"),
    }
    h.push_str(
        "<h2>Variables</h2>\n<table border=\"1\"><tr><th>vr</th><th>name</th><th>causality</th><th>variability</th>\
         <th>type</th><th>unit</th><th>start (baked)</th><th>range / dependencies</th><th>description</th></tr>\n",
    );
    for (vr, v) in spec.vars.iter().enumerate() {
        let start = if matches!(v.causality, Causality::Parameter | Causality::Input) {
            format!("{}", values.get(vr).copied().unwrap_or(v.start))
        } else {
            String::new()
        };
        let extra = match v.causality {
            Causality::Output if v.depends_on.is_empty() => "state only".to_string(),
            Causality::Output => {
                let n: Vec<_> = v.depends_on.iter().map(|&d| spec.vars[d as usize].name.as_ref()).collect();
                format!("direct feedthrough from {}", n.join(", "))
            }
            Causality::Parameter => v.range_text(),
            _ => String::new(),
        };
        h.push_str(&format!(
            "<tr><td>{vr}</td><td>{}</td><td>{:?}</td><td>{:?}</td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            xml_escape(&v.name),
            v.causality,
            v.variability,
            v.ty,
            xml_escape(&v.unit),
            start,
            xml_escape(&extra),
            xml_escape(&v.description)
        ));
    }
    h.push_str("</table>\n");
    h.push_str(&format!(
        "<p>{}</p>\n</body></html>\n",
        if spec.variable_step {
            "Accepts any communication step size h &gt; 0."
        } else {
            "Sampled block: every communication step must equal its sample time (DefaultExperiment stepSize)."
        }
    ));
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_registered_kind_has_its_equations_embedded() {
        for k in torsion_blocks::kinds() {
            let (_, text) = source_of(k.kind).unwrap_or_else(|| panic!("no source file for {}", k.kind));
            assert!(module_doc(text).lines().count() >= 3, "{}: module doc too short", k.kind);
        }
        assert_eq!(module_doc("//! a\n//!\n//! b\nuse x;\n//! no"), "a\n\nb\n");
    }
}
