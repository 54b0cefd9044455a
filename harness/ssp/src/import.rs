//! [`import`]: a `.ssp` archive (or a folder with `SystemStructure.ssd`) → a [`SystemDesc`].
//!
//! The SSD is read into [`Ssd`] by [`import_ssd`], which checks the structure the SSP
//! 1.0 schema prescribes for the elements torsion reads (required attributes, allowed
//! children) and refuses what torsion does not support — each error names the file, the
//! element (with its line) and what is wrong. Then every component's FMU is looked up in
//! the archive: a torsion FMU (one with `resources/torsion.json`) becomes a native block
//! of its kind and structural arguments, any other FMU a `Kind::Fmu` instance; connectors,
//! bindings and connections are checked against the FMUs' variables. FMUs whose files
//! must outlive the import (foreign FMUs, torsion FMUs with resource-file arguments) go to
//! the import cache [`cache_root`].

use crate::error::Error;
use crate::fmu::{fmu_variables, torsion_config, FmuVar};
use crate::ssd::*;
use roxmltree::{Document, Node};
use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use torsion_core::{Causality, VarType};
use torsion_master::{Change, Connection, Coupling, InstanceDesc, Kind, Record, SystemDesc};

type R<T> = Result<T, Error>;

struct Ctx<'a> {
    file: &'a str,
    /// Byte offsets of the line starts of the document's text.
    lines: Vec<usize>,
}

impl<'a> Ctx<'a> {
    fn new(file: &'a str, doc: &Document) -> Self {
        let text = doc.input_text();
        let lines = std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect();
        Ctx { file, lines }
    }
    /// The 1-based line of byte offset `pos`, by binary search (roxmltree's `text_pos_at`
    /// scans the text from its start: one label per element made reading O(size²)).
    fn line(&self, pos: usize) -> usize {
        self.lines.partition_point(|&s| s <= pos)
    }
    /// `<prefix:Name name="..."> (line L)` of node `n`.
    fn name(&self, n: Node) -> String {
        let row = self.line(n.range().start);
        let prefix = match n.tag_name().namespace() {
            Some(NS_SSD) => "ssd:",
            Some(NS_SSC) => "ssc:",
            Some(NS_SSV) => "ssv:",
            Some(NS_OSP) => "osp:",
            _ => "",
        };
        let label = n.attribute("name").map(|s| format!(" name=\"{s}\"")).unwrap_or_default();
        format!("<{prefix}{}{label}> (line {row})", n.tag_name().name())
    }
    fn err(&self, n: Node, msg: impl Into<String>) -> Error {
        Error::at(self.file, self.name(n), msg)
    }
    fn req<'b>(&self, n: Node<'b, '_>, attr: &str) -> R<&'b str> {
        n.attribute(attr).ok_or_else(|| self.err(n, format!("schema: the required attribute '{attr}' is missing")))
    }
    fn num(&self, n: Node, attr: &str) -> R<Option<f64>> {
        match n.attribute(attr) {
            None => Ok(None),
            Some(s) => s
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .map(Some)
                .ok_or_else(|| self.err(n, format!("schema: attribute {attr}=\"{s}\" is not a finite number"))),
        }
    }
    fn unexpected(&self, n: Node, parent: &str) -> Error {
        self.err(n, format!("schema: element not allowed in {parent}"))
    }
}

fn elems<'a, 'i>(n: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    n.children().filter(|c| c.is_element())
}

fn is(n: Node, ns: &str, name: &str) -> bool {
    n.tag_name().namespace() == Some(ns) && n.tag_name().name() == name
}

fn var_type(c: &Ctx, n: Node) -> R<Option<(VarType, Option<String>)>> {
    for t in elems(n) {
        if t.tag_name().namespace() != Some(NS_SSC) && t.tag_name().namespace() != Some(NS_SSV) {
            continue;
        }
        let ty = match t.tag_name().name() {
            "Real" => VarType::Real,
            "Integer" => VarType::Integer,
            "Boolean" => VarType::Boolean,
            "String" | "Enumeration" | "Binary" => {
                return Err(c.err(t, "not supported: torsion variables are Real, Integer or Boolean"))
            }
            _ => continue,
        };
        return Ok(Some((ty, t.attribute("unit").map(str::to_string))));
    }
    Ok(None)
}

fn parameter_set(c: &Ctx, set: Node, prefix: &str, out: &mut Vec<(Binding, String)>) -> R<()> {
    if !is(set, NS_SSV, "ParameterSet") {
        return Err(c.err(set, "schema: expected <ssv:ParameterSet>"));
    }
    c.req(set, "version")?;
    c.req(set, "name")?;
    for ps in elems(set) {
        if is(ps, NS_SSV, "Parameters") {
            for p in elems(ps) {
                if !is(p, NS_SSV, "Parameter") {
                    return Err(c.unexpected(p, "<ssv:Parameters>"));
                }
                let name = c.req(p, "name")?;
                let Some(v) = elems(p).find(|v| v.tag_name().namespace() == Some(NS_SSV)) else {
                    return Err(c.err(p, "schema: the parameter has no value element"));
                };
                let ty = match v.tag_name().name() {
                    "Real" => VarType::Real,
                    "Integer" => VarType::Integer,
                    "Boolean" => VarType::Boolean,
                    _ => return Err(c.err(v, "not supported: only Real, Integer and Boolean parameter values")),
                };
                let s = c.req(v, "value")?;
                let value = match ty {
                    VarType::Boolean => match s.trim() {
                        "true" | "1" => 1.0,
                        "false" | "0" => 0.0,
                        _ => return Err(c.err(v, format!("schema: value=\"{s}\" is not a boolean"))),
                    },
                    VarType::Integer => s
                        .trim()
                        .parse::<i64>()
                        .map(|x| x as f64)
                        .map_err(|_| c.err(v, format!("schema: value=\"{s}\" is not an integer")))?,
                    VarType::Real => c.num(v, "value")?.unwrap_or_default(),
                };
                let name = name.strip_prefix(prefix).unwrap_or(name).to_string();
                let unit = v.attribute("unit").map(str::to_string);
                out.push((Binding { name, ty, value, unit }, c.name(p)));
            }
        } else if !is(ps, NS_SSV, "Enumerations")
            && !is(ps, NS_SSV, "Units")
            && !ps.tag_name().name().ends_with("Annotations")
        {
            return Err(c.unexpected(ps, "<ssv:ParameterSet>"));
        }
    }
    Ok(())
}

/// Where the archive's entries come from.
enum Archive {
    Zip(Vec<u8>),
    Dir(PathBuf),
}

impl Archive {
    fn get(&self, file: &str, name: &str) -> R<Option<Vec<u8>>> {
        match self {
            Archive::Zip(b) => crate::fmu::entry(b, file, name),
            Archive::Dir(d) => {
                use torsion_core::output::{read_bounded, resolve_inside, MAX_ENTRY_BYTES};
                let Some(p) = resolve_inside(d, name).map_err(|e| Error::at(file, name, e))? else {
                    return Ok(None);
                };
                read_bounded(&p, MAX_ENTRY_BYTES)
                    .map(Some)
                    .map_err(|e| Error::at(file, name, format!("cannot read: {e}")))
            }
        }
    }
}

/// Element labels of a component: its own, its connectors', its bindings'.
type Labels = (String, Vec<String>, Vec<String>);

/// A parsed component with the places of its parts (for errors after parsing).
struct Parsed {
    ssd: Ssd,
    /// Per component: element label, connector labels, binding labels.
    labels: Vec<Labels>,
    /// Per connection: element label.
    conn_labels: Vec<String>,
}

fn parse(text: &str, file: &str, archive: Option<&Archive>) -> R<Parsed> {
    let doc = Document::parse(text)
        .map_err(|e| Error::at(file, "SystemStructure.ssd", format!("not well-formed XML: {e}")))?;
    let c = Ctx::new(file, &doc);
    let root = doc.root_element();
    if !is(root, NS_SSD, "SystemStructureDescription") {
        return Err(c.err(
            root,
            format!("schema: the root element must be <ssd:SystemStructureDescription> in namespace {NS_SSD}"),
        ));
    }
    let version = c.req(root, "version")?;
    if version != "1.0" {
        return Err(c.err(root, format!("version=\"{version}\": only SSP 1.0 is supported")));
    }
    let name = c.req(root, "name")?.to_string();
    let mut system = None;
    let mut units = Vec::new();
    let mut unit_factor: Vec<(String, bool)> = Vec::new();
    let mut start_time = 0.0;
    let mut stop_time = None;
    let mut base_step = None;
    let mut dexp = None;
    for ch in elems(root) {
        match (ch.tag_name().namespace(), ch.tag_name().name()) {
            (Some(NS_SSD), "System") if system.is_none() => system = Some(ch),
            (Some(NS_SSD), "Units") => {
                for u in elems(ch) {
                    if !is(u, NS_SSC, "Unit") {
                        return Err(c.unexpected(u, "<ssd:Units>"));
                    }
                    let un = c.req(u, "name")?.to_string();
                    let Some(b) = elems(u).find(|b| is(*b, NS_SSC, "BaseUnit")) else {
                        return Err(c.err(u, "schema: <ssc:BaseUnit> is missing"));
                    };
                    let plain = c.num(b, "factor")?.unwrap_or(1.0) == 1.0 && c.num(b, "offset")?.unwrap_or(0.0) == 0.0;
                    let mut base = Vec::new();
                    for a in b.attributes() {
                        if a.name() != "factor" && a.name() != "offset" {
                            let e = a.value().trim().parse::<i32>().map_err(|_| {
                                c.err(b, format!("schema: {}=\"{}\" is not an integer exponent", a.name(), a.value()))
                            })?;
                            base.push((a.name().to_string(), e));
                        }
                    }
                    unit_factor.push((un.clone(), plain));
                    units.push((un, base));
                }
            }
            (Some(NS_SSD), "DefaultExperiment") => {
                dexp = Some(ch);
                start_time = c.num(ch, "startTime")?.unwrap_or(0.0);
                stop_time = c.num(ch, "stopTime")?;
                for a in elems(ch) {
                    if !is(a, NS_SSD, "Annotations") {
                        return Err(c.unexpected(a, "<ssd:DefaultExperiment>"));
                    }
                    for an in elems(a) {
                        if c.req(an, "type")? != OSP_TYPE {
                            continue;
                        }
                        for alg in an.descendants().filter(|n| is(*n, NS_OSP, "FixedStepAlgorithm")) {
                            base_step = Some(c.num(alg, "baseStepSize")?.ok_or_else(|| {
                                c.err(alg, "schema: the required attribute 'baseStepSize' is missing")
                            })?);
                        }
                        if let Some(other) = an.descendants().find(|n| {
                            n.tag_name().namespace() == Some(NS_OSP)
                                && n.tag_name().name().ends_with("Algorithm")
                                && n.tag_name().name() != "FixedStepAlgorithm"
                                && n.tag_name().name() != "Algorithm"
                        }) {
                            return Err(c.err(other, "not supported: torsion runs osp:FixedStepAlgorithm only"));
                        }
                    }
                }
            }
            (Some(NS_SSD), "Enumerations" | "Annotations" | "MetaData") => {}
            _ => return Err(c.unexpected(ch, "<ssd:SystemStructureDescription>")),
        }
    }
    let system = system.ok_or_else(|| c.err(root, "schema: <ssd:System> is missing"))?;
    let base_step = base_step.ok_or_else(|| {
        Error::at(
            file,
            dexp.map(|d| c.name(d)).unwrap_or_else(|| "<ssd:DefaultExperiment>".into()),
            "no base step: torsion needs <ssd:DefaultExperiment> with the annotation com.opensimulationplatform \
             <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize=\"...\"/></osp:Algorithm>",
        )
    })?;
    if base_step.is_nan() || base_step <= 0.0 {
        return Err(Error::at(file, "<osp:FixedStepAlgorithm>", format!("baseStepSize = {base_step} must be > 0")));
    }
    let sys_name = c.req(system, "name")?.to_string();
    let mut components = Vec::new();
    let mut labels = Vec::new();
    let mut connections = Vec::new();
    let mut conn_labels = Vec::new();
    let mut experiment = None;
    for ch in elems(system) {
        match (ch.tag_name().namespace(), ch.tag_name().name()) {
            (Some(NS_SSD), "Connectors") => {
                return Err(c.err(ch, "not supported: connectors of the system itself (system ports)"))
            }
            (Some(NS_SSD), "ParameterBindings") => {
                return Err(c.err(ch, "not supported: parameter bindings of the system (bind each component)"))
            }
            (Some(NS_SSD), "SignalDictionaries") => return Err(c.err(ch, "not supported: signal dictionaries")),
            (Some(NS_SSD), "Elements") => {
                for el in elems(ch) {
                    if is(el, NS_SSD, "System") {
                        return Err(c.err(el, "not supported: nested systems (flatten the system into components)"));
                    }
                    if is(el, NS_SSD, "SignalDictionaryReference") {
                        return Err(c.err(el, "not supported: signal dictionaries"));
                    }
                    if !is(el, NS_SSD, "Component") {
                        return Err(c.unexpected(el, "<ssd:Elements>"));
                    }
                    let (comp, lab) = component(&c, el, archive)?;
                    components.push(comp);
                    labels.push(lab);
                }
            }
            (Some(NS_SSD), "Connections") => {
                for cn in elems(ch) {
                    if !is(cn, NS_SSD, "Connection") {
                        return Err(c.unexpected(cn, "<ssd:Connections>"));
                    }
                    let Some(se) = cn.attribute("startElement") else {
                        return Err(c.err(cn, "not supported: a connection from a system connector (no startElement)"));
                    };
                    let Some(ee) = cn.attribute("endElement") else {
                        return Err(c.err(cn, "not supported: a connection to a system connector (no endElement)"));
                    };
                    let sc = c.req(cn, "startConnector")?;
                    let ec = c.req(cn, "endConnector")?;
                    for t in elems(cn) {
                        let n = t.tag_name().name();
                        if is(t, NS_SSC, "LinearTransformation") {
                            let f = c.num(t, "factor")?.unwrap_or(1.0);
                            let o = c.num(t, "offset")?.unwrap_or(0.0);
                            if f != 1.0 || o != 0.0 {
                                return Err(c.err(t, format!(
                                    "not supported: a linear transformation (factor {f}, offset {o}); torsion connections copy values unchanged"
                                )));
                            }
                        } else if n.ends_with("Transformation") {
                            return Err(c.err(t, "not supported: connection transformations"));
                        } else if n != "ConnectionGeometry" && n != "Annotations" {
                            return Err(c.unexpected(t, "<ssd:Connection>"));
                        }
                    }
                    connections.push((se.to_string(), sc.to_string(), ee.to_string(), ec.to_string()));
                    conn_labels.push(format!("{} {se}.{sc} -> {ee}.{ec}", c.name(cn)));
                }
            }
            (Some(NS_SSD), "Annotations") => {
                for an in elems(ch) {
                    if an.attribute("type") == Some(TORSION_TYPE) {
                        if let Some(e) = elems(an).find(|e| e.tag_name().name() == "Experiment") {
                            experiment = Some(torsion_experiment(&c, e)?);
                        }
                    }
                }
            }
            (Some(NS_SSD), "SystemGeometry" | "GraphicalElements" | "ElementGeometry") => {}
            _ => return Err(c.unexpected(ch, "<ssd:System>")),
        }
    }
    // Unit conversions: a connection between connectors of different units is refused
    // unless both units are the same base-unit product without factor or offset.
    // (looked up by hash: the check is linear in the numbers of connections, connectors and units)
    let mut connector_unit: HashMap<(&str, &str), Option<&str>> = HashMap::new();
    for x in &components {
        for y in &x.connectors {
            connector_unit.entry((x.name.as_str(), y.name.as_str())).or_insert(y.unit.as_deref());
        }
    }
    let mut unit_def: HashMap<&str, &Vec<(String, i32)>> = HashMap::new();
    for (n, b) in &units {
        unit_def.entry(n.as_str()).or_insert(b);
    }
    let mut unit_plain: HashMap<&str, bool> = HashMap::new();
    for (n, p) in &unit_factor {
        unit_plain.entry(n.as_str()).or_insert(*p);
    }
    for (j, (se, sc, ee, ec)) in connections.iter().enumerate() {
        let unit = |e: &str, k: &str| connector_unit.get(&(e, k)).copied().flatten();
        if let (Some(a), Some(b)) = (unit(se, sc), unit(ee, ec)) {
            let def = |u: &str| unit_def.get(u).copied();
            let plain = |u: &str| unit_plain.get(u).copied().unwrap_or(true);
            if a != b && (def(a) != def(b) || !plain(a) || !plain(b)) {
                return Err(Error::at(
                    file,
                    conn_labels[j].clone(),
                    format!("not supported: unit conversion from '{a}' to '{b}'"),
                ));
            }
        }
    }
    units.sort();
    Ok(Parsed {
        ssd: Ssd {
            name,
            system: sys_name,
            components,
            connections,
            units,
            start_time,
            stop_time,
            base_step,
            experiment,
        },
        labels,
        conn_labels,
    })
}

fn component(c: &Ctx, el: Node, archive: Option<&Archive>) -> R<(Component, Labels)> {
    let name = c.req(el, "name")?.to_string();
    let source = c.req(el, "source")?.to_string();
    if let Some(t) = el.attribute("type") {
        if t != FMU_TYPE {
            return Err(c.err(el, format!("not supported: component type '{t}' (only FMUs, {FMU_TYPE})")));
        }
    }
    let mut connectors = Vec::new();
    let mut clabels = Vec::new();
    let mut bindings = Vec::new();
    let mut step = None;
    let mut interface = torsion_master::desc::FmuInterfaceText::default();
    for ch in elems(el) {
        match (ch.tag_name().namespace(), ch.tag_name().name()) {
            (Some(NS_SSD), "Connectors") => {
                for k in elems(ch) {
                    if !is(k, NS_SSD, "Connector") {
                        return Err(c.unexpected(k, "<ssd:Connectors>"));
                    }
                    let kname = c.req(k, "name")?.to_string();
                    let kind = c.req(k, "kind")?.to_string();
                    if !matches!(
                        kind.as_str(),
                        "input" | "output" | "parameter" | "calculatedParameter" | "inout" | "structuralParameter"
                    ) {
                        return Err(c.err(k, format!("schema: kind=\"{kind}\" is not a connector kind")));
                    }
                    let (ty, unit) = var_type(c, k)?.unwrap_or((VarType::Real, None));
                    connectors.push(Connector { name: kname, kind, ty, unit });
                    clabels.push(c.name(k));
                }
            }
            (Some(NS_SSD), "ParameterBindings") => {
                for b in elems(ch) {
                    if !is(b, NS_SSD, "ParameterBinding") {
                        return Err(c.unexpected(b, "<ssd:ParameterBindings>"));
                    }
                    let prefix = b.attribute("prefix").unwrap_or("");
                    if let Some(m) = elems(b).find(|m| is(*m, NS_SSD, "ParameterMapping")) {
                        return Err(c.err(m, "not supported: parameter mappings"));
                    }
                    if let Some(t) = b.attribute("type") {
                        if t != "application/x-ssp-parameter-set" {
                            return Err(c.err(b, format!("not supported: parameter binding type '{t}'")));
                        }
                    }
                    match b.attribute("source") {
                        Some(src) => {
                            let file = format!("{}!{src}", c.file);
                            let bytes =
                                archive.map(|a| a.get(c.file, src)).transpose()?.flatten().ok_or_else(|| {
                                    c.err(b, format!("the parameter file '{src}' is not in the archive"))
                                })?;
                            let text = String::from_utf8(bytes).map_err(|_| Error::at(&file, src, "not UTF-8"))?;
                            let d = Document::parse(&text)
                                .map_err(|e| Error::at(&file, src, format!("not well-formed XML: {e}")))?;
                            let cc = Ctx::new(&file, &d);
                            parameter_set(&cc, d.root_element(), prefix, &mut bindings)?;
                        }
                        None => {
                            for v in elems(b) {
                                if is(v, NS_SSD, "ParameterValues") {
                                    for set in elems(v) {
                                        parameter_set(c, set, prefix, &mut bindings)?;
                                    }
                                } else if !is(v, NS_SSD, "Annotations") {
                                    return Err(c.unexpected(v, "<ssd:ParameterBinding>"));
                                }
                            }
                        }
                    }
                }
            }
            (Some(NS_SSD), "Annotations") => {
                for an in elems(ch) {
                    if an.attribute("type") == Some(TORSION_FMU_TYPE) {
                        for e in elems(an) {
                            if !is(e, NS_TORSION, "Interface") {
                                return Err(c.unexpected(e, "<ssc:Annotation type=\"org.torsion.fmu\">"));
                            }
                            interface = torsion_interface(c, e)?;
                        }
                    }
                    if an.attribute("type") == Some(OSP_TYPE) {
                        if let Some(h) = elems(an).find(|h| is(*h, NS_OSP, "StepSizeHint")) {
                            step = Some(
                                c.num(h, "value")?
                                    .ok_or_else(|| c.err(h, "schema: the required attribute 'value' is missing"))?,
                            );
                        }
                    }
                }
            }
            (Some(NS_SSD), "ElementGeometry") => {}
            _ => return Err(c.unexpected(ch, "<ssd:Component>")),
        }
    }
    let blabels = bindings.iter().map(|(_, l)| l.clone()).collect();
    let bindings = bindings.into_iter().map(|(b, _)| b).collect();
    Ok((Component { name, source, connectors, bindings, step, interface }, (c.name(el), clabels, blabels)))
}

/// `<torsion:Interface interface="…" solver="…" rtol="…" atol="…" max_step="…"/>` (all optional;
/// the values are checked where the description is made, with the component named).
fn torsion_interface(c: &Ctx, e: Node) -> R<torsion_master::desc::FmuInterfaceText> {
    let mut t = torsion_master::desc::FmuInterfaceText::default();
    for a in e.attributes() {
        if a.namespace().is_some() {
            continue;
        }
        match a.name() {
            "interface" => t.interface = Some(a.value().to_string()),
            "solver" => t.solver = Some(a.value().to_string()),
            "rtol" => t.rtol = c.num(e, "rtol")?,
            "atol" => t.atol = c.num(e, "atol")?,
            "max_step" => t.max_step = c.num(e, "max_step")?,
            other => {
                return Err(c.err(
                    e,
                    format!(
                    "<torsion:Interface> has no attribute '{other}' (allowed: interface, solver, rtol, atol, max_step)"
                ),
                ))
            }
        }
    }
    Ok(t)
}

fn torsion_experiment(c: &Ctx, e: Node) -> R<Experiment> {
    let mut x = Experiment {
        title: e.attribute("title").map(str::to_string),
        coupling: e.attribute("coupling").unwrap_or("gauss_seidel").to_string(),
        every: 1,
        ..Default::default()
    };
    if let Some(s) = e.attribute("every") {
        x.every = s.parse().map_err(|_| c.err(e, format!("every=\"{s}\" is not a count")))?;
    }
    for r in elems(e) {
        match r.tag_name().name() {
            "Record" => x.records.push((c.req(r, "path")?.to_string(), c.req(r, "alias")?.to_string())),
            "Change" => x.changes.push((
                c.num(r, "t")?.ok_or_else(|| c.err(r, "'t' is missing"))?,
                c.req(r, "path")?.to_string(),
                c.num(r, "value")?.ok_or_else(|| c.err(r, "'value' is missing"))?,
            )),
            "Rate" => {
                let m = c.req(r, "m")?;
                let m = m.parse::<u32>().map_err(|_| c.err(r, format!("m=\"{m}\" is not a rate multiple")))?;
                x.rates.push((c.req(r, "instance")?.to_string(), m));
            }
            _ => return Err(c.unexpected(r, "<torsion:Experiment>")),
        }
    }
    Ok(x)
}

/// Parse and check an SSD text (named `file` in errors) without looking at FMUs or
/// parameter files (bindings with `source` are refused).
pub fn import_ssd(text: &str, file: &str) -> R<Ssd> {
    parse(text, file, None).map(|p| p.ssd)
}

/// Folder of the import cache: `$TMPDIR/torsion-ssp-fmus`.
pub fn cache_root() -> PathBuf {
    std::env::temp_dir().join("torsion-ssp-fmus")
}

/// The cache entry of the FMU `bytes` named `name` (its file name in the archive): the
/// folder `cache_root()/<key>` holding `<name>` and, when `resources` is set, the FMU's
/// `resources/` tree. `<key>` is the FNV-1a hash and length of the bytes; the folder is
/// reused when its `<name>` has the same bytes (another `<key>-N` otherwise), so one FMU
/// is unpacked once per machine, whatever the number of imports, and a file found there
/// is never overwritten. Files are written under a temporary name and renamed, the FMU
/// itself last (its presence marks a complete entry), so concurrent imports (shards of a
/// study) do not see half-written files. Returns the key (folder name).
fn cache_fmu(bytes: &[u8], name: &str, resources: bool, file: &str) -> R<String> {
    let root = cache_root();
    let io = |p: &Path, e: std::io::Error| Error::Io { file: file.to_string(), msg: format!("{}: {e}", p.display()) };
    let base = format!("{:016x}-{}", torsion_core::fnv1a64(bytes), bytes.len());
    for n in 1..=16 {
        let key = if n == 1 { base.clone() } else { format!("{base}-{n}") };
        let dir = root.join(&key);
        let fmu = dir.join(name);
        match std::fs::read(&fmu) {
            Ok(b) if b == bytes => return Ok(key),
            Ok(_) => continue,
            Err(_) => {}
        }
        std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
        if resources {
            unpack_resources(bytes, file, &dir.join("resources"))?;
        }
        write_new(&fmu, bytes).map_err(|e| io(&fmu, e))?;
        return Ok(key);
    }
    Err(Error::Io {
        file: file.to_string(),
        msg: format!("{}: 16 cache entries with this hash hold other files", root.join(base).display()),
    })
}

/// Write `bytes` to `p` through a temporary file and a rename; an existing `p` with the
/// same bytes is left alone.
fn write_new(p: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    if std::fs::read(p).is_ok_and(|b| b == bytes) {
        return Ok(());
    }
    let tmp = p.with_file_name(format!(
        ".{}.{}-{}.partial",
        p.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default(),
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, p).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// Unpack every entry under `resources/` of the FMU `bytes` into `dir`.
fn unpack_resources(bytes: &[u8], file: &str, dir: &Path) -> R<()> {
    use torsion_core::output::{MAX_ARCHIVE_BYTES, MAX_ARCHIVE_ENTRIES, MAX_ENTRY_BYTES};
    let mut z = zip::ZipArchive::new(std::io::Cursor::new(bytes))
        .map_err(|e| Error::at(file, "(archive)", crate::fmu::zip_error(&e)))?;
    if z.len() > MAX_ARCHIVE_ENTRIES {
        return Err(Error::at(
            file,
            "(archive)",
            format!("{} entries, more than the limit of {MAX_ARCHIVE_ENTRIES} entries per archive", z.len()),
        ));
    }
    let mut total = 0u64;
    for i in 0..z.len() {
        let mut e = z.by_index(i).map_err(|e| Error::at(file, "(archive)", crate::fmu::zip_error(&e)))?;
        let name = e.name().to_string();
        if let Some(rest) = name.strip_prefix("resources/") {
            if rest.is_empty() || rest.contains("..") || rest.ends_with('/') {
                continue;
            }
            let big = |n: u64, what: &str, max: u64| {
                Error::at(file, &name, format!("{n} bytes uncompressed{what}, more than the limit of {max} bytes"))
            };
            if e.size() > MAX_ENTRY_BYTES {
                return Err(big(e.size(), "", MAX_ENTRY_BYTES));
            }
            let mut b = Vec::new();
            (&mut e)
                .take(MAX_ENTRY_BYTES + 1)
                .read_to_end(&mut b)
                .map_err(|e| Error::at(file, &name, crate::fmu::io_zip_error(&e)))?;
            if b.len() as u64 > MAX_ENTRY_BYTES {
                return Err(big(b.len() as u64, "", MAX_ENTRY_BYTES));
            }
            total += b.len() as u64;
            if total > MAX_ARCHIVE_BYTES {
                return Err(big(total, " in all", MAX_ARCHIVE_BYTES));
            }
            let p = dir.join(rest);
            if let Some(parent) = p.parent() {
                let _ = std::fs::create_dir_all(parent);
            }
            write_new(&p, &b).map_err(|e| Error::Io { file: p.display().to_string(), msg: e.to_string() })?;
        }
    }
    Ok(())
}

/// An FMU of the archive as the components using it see it.
struct Loaded {
    kind: Kind,
    args: torsion_blocks::Args,
    params: torsion_master::desc::Params,
    vars: Vec<FmuVar>,
    /// Index into `vars` by name (the first variable of a name).
    by_name: HashMap<String, usize>,
    /// Its file is in [`cache_root`] (a foreign FMU).
    cached: bool,
}

/// Why the FMU of `l` has variable `name` but cannot exchange it (a String, Binary or Clock
/// variable, an array the importer cannot use), as `({causality}) cannot be …: {reason}` from
/// the importer's own rule ([`torsion_fmu::Fmu::why_unusable_in`]); `None` if it has no such
/// variable. A torsion block's FMU (imported as the block) has none.
fn unusable(l: &Loaded, name: &str) -> Option<String> {
    let Kind::Fmu(rel) = &l.kind else { return None };
    let (causality, why) = torsion_fmu::Fmu::why_unusable_in(&cache_root().join(rel), name)?;
    Some(format!("({causality}) cannot be connected or bound: {why}"))
}

/// The message for a connector `name` the FMU `source` of `l` has no usable variable for.
fn no_variable(l: &Loaded, source: &str, name: &str) -> String {
    match unusable(l, name) {
        Some(why) => format!("the FMU '{source}': variable '{name}' {why}"),
        None => format!("the FMU '{source}' has no variable '{name}'"),
    }
}

/// Unpack and read the FMU `comp.source` of `archive` (`label`: the component, in errors).
fn load_fmu(archive: &Archive, file: &str, ssd_file: &str, comp: &Component, label: &str) -> R<Loaded> {
    let file_name = |source: &str| Path::new(source).file_name().map(|f| f.to_string_lossy().into_owned());
    let bytes = archive
        .get(file, &comp.source)?
        .ok_or_else(|| Error::at(ssd_file, label, format!("the FMU '{}' is not in the archive", comp.source)))?;
    let fmu_file = format!("{file}!{}", comp.source);
    let cfg = torsion_config(&bytes, &fmu_file)?;
    let mut cached = false;
    let (kind, args, params, vars) = match cfg {
        Some(cfg) => {
            let needs_files = cfg.args.values().any(|a| matches!(a, torsion_fmi::config::ArgValue::Resource(_)));
            let res = if needs_files {
                let name = file_name(&comp.source).unwrap_or_else(|| "model.fmu".into());
                let key = cache_fmu(&bytes, &name, true, &fmu_file)?;
                Some(cache_root().join(key).join("resources"))
            } else {
                None
            };
            let args = cfg.block_args(res.as_deref()).map_err(|e| Error::at(&fmu_file, "resources/torsion.json", e))?;
            let block = torsion_blocks::create(&cfg.kind, &args)
                .map_err(|e| Error::at(&fmu_file, "resources/torsion.json", e.to_string()))?;
            let vars = FmuVar::of_block(block.spec());
            let mut params = torsion_master::desc::Params::default();
            for (n, x) in &cfg.values {
                params.set(n, *x);
            }
            (Kind::Block(cfg.kind.clone()), args, params, vars)
        }
        None => {
            let vars = fmu_variables(&bytes, &fmu_file)?;
            let Some(name) = file_name(&comp.source) else {
                return Err(Error::at(ssd_file, label, format!("source=\"{}\" names no file", comp.source)));
            };
            let key = cache_fmu(&bytes, &name, false, &fmu_file)?;
            cached = true;
            (Kind::Fmu(format!("{key}/{name}")), Default::default(), Default::default(), vars)
        }
    };
    let mut by_name = HashMap::with_capacity(vars.len());
    for (i, v) in vars.iter().enumerate() {
        by_name.entry(v.name.clone()).or_insert(i);
    }
    Ok(Loaded { kind, args, params, vars, by_name, cached })
}

/// Read the `.ssp` archive (or a folder holding `SystemStructure.ssd`) at `path` into a
/// checked description (module doc). A foreign FMU is copied out of the archive into the
/// import cache ([`cache_root`], one folder per distinct FMU, see `cache_fmu`), which
/// becomes the description's `base_dir`; its instance is `Kind::Fmu("<key>/<file>")`.
/// The description therefore stays runnable after `import` returns, in this and in later
/// processes; the cache is never cleaned by torsion (delete the folder to reclaim it).
pub fn import(path: &Path) -> R<SystemDesc> {
    let file = path.display().to_string();
    let archive = if path.is_dir() {
        Archive::Dir(path.to_path_buf())
    } else {
        let bytes = torsion_core::output::read_bounded(path, torsion_core::output::MAX_ARCHIVE_BYTES)
            .map_err(|e| Error::Io { file: file.clone(), msg: format!("cannot read: {e}") })?;
        if zip::ZipArchive::new(std::io::Cursor::new(&bytes)).is_err() {
            return Err(Error::at(&file, "(archive)", "not an SSP archive: the file is not a zip file"));
        }
        Archive::Zip(bytes)
    };
    let ssd_bytes = archive.get(&file, "SystemStructure.ssd")?.ok_or_else(|| {
        Error::at(&file, "SystemStructure.ssd", "the archive has no SystemStructure.ssd (the system structure)")
    })?;
    let text = String::from_utf8(ssd_bytes).map_err(|_| Error::at(&file, "SystemStructure.ssd", "not UTF-8"))?;
    let ssd_file = format!("{file}!SystemStructure.ssd");
    let p = parse(&text, &ssd_file, Some(&archive))?;
    let ssd = &p.ssd;
    let mut desc = SystemDesc::new(ssd.base_step);
    desc.start_time = ssd.start_time;
    desc.stop_time = ssd.stop_time;
    let mut uses_cache = false;
    // each FMU of the archive is unpacked and read once, however many components it serves
    let mut loaded: HashMap<&str, std::rc::Rc<Loaded>> = HashMap::new();
    for (ci, comp) in ssd.components.iter().enumerate() {
        let (label, klabels, blabels) = &p.labels[ci];
        let l = match loaded.get(comp.source.as_str()) {
            Some(l) => l.clone(),
            None => {
                let l = std::rc::Rc::new(load_fmu(&archive, &file, &ssd_file, comp, label)?);
                loaded.insert(comp.source.as_str(), l.clone());
                l
            }
        };
        uses_cache |= l.cached;
        let (kind, args, mut params, vars) = (l.kind.clone(), l.args.clone(), l.params.clone(), &l.vars);
        let by_name = &l.by_name;
        for (k, kl) in comp.connectors.iter().zip(klabels) {
            let Some(v) = by_name.get(k.name.as_str()).map(|&i| &vars[i]) else {
                return Err(Error::at(&ssd_file, format!("{label} {kl}"), no_variable(&l, &comp.source, &k.name)));
            };
            let want = match k.kind.as_str() {
                "input" => Causality::Input,
                "output" => Causality::Output,
                _ => v.causality,
            };
            if v.causality != want {
                return Err(Error::at(
                    &ssd_file,
                    format!("{label} {kl}"),
                    format!("kind=\"{}\" but '{}' of '{}' is a {:?}", k.kind, k.name, comp.source, v.causality),
                ));
            }
        }
        let mut bound: HashMap<&str, &String> = HashMap::with_capacity(comp.bindings.len());
        for (b, bl) in comp.bindings.iter().zip(blabels) {
            let at = || format!("{label} {bl}");
            if let Some(first) = bound.insert(b.name.as_str(), bl) {
                return Err(Error::at(
                    &ssd_file,
                    at(),
                    format!("duplicate binding: '{}' is already bound by {first}; bind each parameter once", b.name),
                ));
            }
            let ok = by_name
                .get(b.name.as_str())
                .map(|&i| &vars[i])
                .filter(|v| matches!(v.causality, Causality::Parameter | Causality::Input) || v.start_settable);
            if let Some(v) = ok {
                let fits = b.ty == v.ty || (b.ty == VarType::Integer && v.ty == VarType::Real);
                if !fits {
                    return Err(Error::at(
                        &ssd_file,
                        at(),
                        format!(
                            "binding type mismatch: an ssv:{:?} value for '{}', which is {:?} in the FMU '{}'",
                            b.ty, b.name, v.ty, comp.source
                        ),
                    ));
                }
                if let (Some(bu), Some(vu)) = (&b.unit, &v.unit) {
                    if bu != vu {
                        return Err(Error::at(
                            &ssd_file,
                            at(),
                            format!(
                                "binding unit mismatch: '{}' is given in '{bu}', the FMU '{}' declares it in '{vu}' (unit conversion of bindings is not supported)",
                                b.name, comp.source
                            ),
                        ));
                    }
                }
            }
            if ok.is_none() {
                let why = match unusable(&l, &b.name) {
                    Some(why) => format!("the FMU '{}': variable '{}' {why}", comp.source, b.name),
                    None => format!("the FMU '{}' has no parameter or input '{}'", comp.source, b.name),
                };
                return Err(Error::at(
                    &ssd_file,
                    format!("{label} {bl}"),
                    format!("binding for unknown parameter: {why}"),
                ));
            }
            params.set(&b.name, b.value);
        }
        let interface = torsion_master::desc::FmuInterface::parse(&comp.interface)
            .map_err(|e| Error::at(&ssd_file, label.clone(), format!("annotation {TORSION_FMU_TYPE}: {e}")))?;
        // torsion's own FMUs become native blocks: their Co-Simulation, nothing to choose.
        let block = matches!(kind, Kind::Block(_));
        if block && matches!(interface, torsion_master::desc::FmuInterface::ModelExchange(_)) {
            return Err(Error::at(
                &ssd_file,
                label.clone(),
                format!(
                    "annotation {TORSION_FMU_TYPE}: the FMU '{}' is a torsion block (resources/torsion.json), a \
                     Co-Simulation FMU: it has no Model Exchange interface",
                    comp.source
                ),
            ));
        }
        let interface = if block { Default::default() } else { interface };
        let mut inst = InstanceDesc { kind, args, params, interface, ..InstanceDesc::block(&comp.name, "") };
        if ssd.experiment.is_none() {
            if let Some(h) = comp.step {
                let m = (h / ssd.base_step).round();
                if m < 1.0 || ((m * ssd.base_step - h) / h).abs() > 1e-9 {
                    return Err(Error::at(
                        &ssd_file,
                        label.clone(),
                        format!("osp:StepSizeHint {h} is not an integer multiple of the base step {}", ssd.base_step),
                    ));
                }
                if m > 1.0 {
                    inst.rate = Some(m as u32);
                }
            }
        }
        desc.instances.push(inst);
    }
    let mut component_of: HashMap<&str, usize> = HashMap::with_capacity(ssd.components.len());
    let mut connectors: std::collections::HashSet<(usize, &str)> = std::collections::HashSet::new();
    for (ci, x) in ssd.components.iter().enumerate() {
        component_of.entry(x.name.as_str()).or_insert(ci);
        connectors.extend(x.connectors.iter().map(|k| (ci, k.name.as_str())));
    }
    for (j, (se, sc, ee, ec)) in ssd.connections.iter().enumerate() {
        for (e, k) in [(se, sc), (ee, ec)] {
            let Some(&ci) = component_of.get(e.as_str()) else {
                return Err(Error::at(&ssd_file, p.conn_labels[j].clone(), format!("there is no component '{e}'")));
            };
            if !connectors.contains(&(ci, k.as_str())) {
                return Err(Error::at(
                    &ssd_file,
                    p.conn_labels[j].clone(),
                    format!("connection to unknown connector: component '{e}' has no connector '{k}'"),
                ));
            }
        }
        desc.connections.push(Connection { from: format!("{se}.{sc}"), to: format!("{ee}.{ec}") });
    }
    match &ssd.experiment {
        Some(x) => {
            desc.title = x.title.clone();
            desc.coupling = match x.coupling.as_str() {
                "gauss_seidel" => Coupling::GaussSeidel,
                "jacobi" => Coupling::Jacobi,
                other => {
                    return Err(Error::at(
                        &ssd_file,
                        "<torsion:Experiment>",
                        format!("coupling=\"{other}\": use gauss_seidel or jacobi"),
                    ))
                }
            };
            desc.recording.every = x.every;
            desc.recording.vars = x.records.iter().map(|(p, a)| Record { path: p.clone(), alias: a.clone() }).collect();
            desc.changes = x.changes.iter().map(|(t, p, v)| Change { t: *t, path: p.clone(), value: *v }).collect();
            let mut index: HashMap<String, usize> = HashMap::with_capacity(desc.instances.len());
            for (i, d) in desc.instances.iter().enumerate() {
                index.entry(d.name.clone()).or_insert(i);
            }
            for (name, m) in &x.rates {
                if let Some(&i) = index.get(name) {
                    desc.instances[i].rate = Some(*m);
                }
            }
        }
        None => {
            // A foreign SSP: libcosim's semantics (Jacobi), every output connector recorded.
            desc.coupling = Coupling::Jacobi;
            for comp in &ssd.components {
                for k in comp.connectors.iter().filter(|k| k.kind == "output") {
                    let path = format!("{}.{}", comp.name, k.name);
                    desc.recording.vars.push(Record { path: path.clone(), alias: path });
                }
            }
        }
    }
    desc.base_dir = uses_cache.then(cache_root);
    if desc.instances.iter().all(|i| matches!(i.kind, Kind::Block(_))) {
        desc.check().map_err(|e| Error::Master { file: file.clone(), source: Box::new(e) })?;
    }
    Ok(desc)
}
