//! The SSD as data ([`Ssd`]) and its canonical text ([`Ssd::to_xml`]).
//!
//! Export builds an [`Ssd`] from a [`SystemDesc`](torsion_master::SystemDesc) and writes
//! it; import reads an SSD into the same structure (crate::import) and turns it into a
//! description. Writing is canonical — elements in the order of the data, attributes in a
//! fixed order, numbers in shortest round-trip form, two-space indentation — so
//! export → import → export gives the same text.

use std::fmt::Write as _;
use torsion_core::VarType;
use torsion_fmi::model::xml_escape;

// Namespaces, written with the prefixes libcosim expects (it matches `ssd:`, `ssc:`, `ssv:`,
// `osp:` literally).
/// Namespace of `ssd:` (SSP 1.0 system structure description).
pub const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
/// Namespace of `ssc:` (SSP 1.0 common types: units, connector types).
pub const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
/// Namespace of `ssv:` (SSP 1.0 parameter values).
pub const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// Namespace of `osp:` (Open Simulation Platform annotations read by libcosim).
pub const NS_OSP: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";
/// torsion's own annotation (coupling, recording, scripted changes, explicit rates).
pub const NS_TORSION: &str = "urn:torsion:ssp:experiment:1";
/// `type` of the OSP annotations (libcosim).
pub const OSP_TYPE: &str = "com.opensimulationplatform";
/// `type` of torsion's annotation.
pub const TORSION_TYPE: &str = "org.torsion.experiment";
/// `type` of torsion's annotation of a component: how a foreign FMU is run
/// (`<torsion:Interface interface="model-exchange" solver="bdf" rtol="1e-06" …/>`).
pub const TORSION_FMU_TYPE: &str = "org.torsion.fmu";
/// The component type of an FMU.
pub const FMU_TYPE: &str = "application/x-fmu-sharedlibrary";

/// A connector of a component.
#[derive(Debug, Clone, PartialEq)]
pub struct Connector {
    /// The FMU variable's name.
    pub name: String,
    /// `input`, `output` (torsion writes only these), `parameter`, ...
    pub kind: String,
    /// `ssc:Real`, `ssc:Integer` or `ssc:Boolean`.
    pub ty: VarType,
    /// Unit name (an entry of [`Ssd::units`]), for reals.
    pub unit: Option<String>,
}

/// One parameter binding value.
#[derive(Debug, Clone, PartialEq)]
pub struct Binding {
    /// The FMU variable's name (parameter or input start value).
    pub name: String,
    /// `ssv:Real`, `ssv:Integer` or `ssv:Boolean` (written as 0/1).
    pub ty: VarType,
    /// The value (an integer or 0/1 for those types).
    pub value: f64,
    /// The `unit` attribute of an `ssv:Real`, if given (checked against the variable's unit).
    pub unit: Option<String>,
}

/// An `ssd:Component` (always an FMU).
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// The instance name.
    pub name: String,
    /// `resources/<file>.fmu`.
    pub source: String,
    /// Inputs and outputs, in the FMU's variable order.
    pub connectors: Vec<Connector>,
    /// Inline parameter values (one `ssd:ParameterBinding` with one `ssv:ParameterSet`).
    pub bindings: Vec<Binding>,
    /// `osp:StepSizeHint` (s): the component's step when it is not the base step.
    pub step: Option<f64>,
    /// torsion's `org.torsion.fmu` annotation: the interface and solver options of kind `fmu`
    /// (`interface`, `solver`, `rtol`, `atol`, `max_step`; SSP has no element for them); all
    /// `None` (no annotation): the FMU's Co-Simulation when it has it, else Model Exchange.
    pub interface: torsion_master::desc::FmuInterfaceText,
}

/// torsion's experiment annotation (what SSP has no element for).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Experiment {
    /// The description's title.
    pub title: Option<String>,
    /// `gauss_seidel` or `jacobi`.
    pub coupling: String,
    /// Recording decimation: every `every`-th communication point.
    pub every: u64,
    /// `(path, alias)`.
    pub records: Vec<(String, String)>,
    /// `(t, path, value)`.
    pub changes: Vec<(f64, String, f64)>,
    /// Instances whose rate multiple is given explicitly: `(instance, m)`.
    pub rates: Vec<(String, u32)>,
}

/// A whole `SystemStructure.ssd`.
#[derive(Debug, Clone, PartialEq)]
pub struct Ssd {
    /// Root `name`.
    pub name: String,
    /// `ssd:System` `name`.
    pub system: String,
    /// The components, in instance order.
    pub components: Vec<Component>,
    /// `(startElement, startConnector, endElement, endConnector)`.
    pub connections: Vec<(String, String, String, String)>,
    /// `(unit name, [(base unit, exponent)])`, sorted by name.
    pub units: Vec<(String, Vec<(String, i32)>)>,
    /// `ssd:DefaultExperiment startTime` (s).
    pub start_time: f64,
    /// `ssd:DefaultExperiment stopTime` (s), if given.
    pub stop_time: Option<f64>,
    /// `osp:FixedStepAlgorithm baseStepSize`.
    pub base_step: f64,
    /// torsion's annotation; `None` in a foreign SSD.
    pub experiment: Option<Experiment>,
}

/// Shortest round-trip text of a real (as in modelDescription.xml).
pub fn real(x: f64) -> String {
    torsion_fmi::model::real_text(x)
}

/// The value text of a binding of type `ty`.
pub fn value_text(ty: VarType, x: f64) -> String {
    match ty {
        VarType::Real => real(x),
        VarType::Integer => format!("{}", x as i64),
        VarType::Boolean => (if x != 0.0 { "true" } else { "false" }).to_string(),
    }
}

/// The SSP element name of a type (`Real`, `Integer`, `Boolean`).
pub fn type_name(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "Real",
        VarType::Integer => "Integer",
        VarType::Boolean => "Boolean",
    }
}

fn attr(s: &mut String, name: &str, value: &str) {
    let _ = write!(s, " {name}=\"{}\"", xml_escape(value));
}

impl Ssd {
    /// The canonical SSD text (module doc).
    pub fn to_xml(&self) -> String {
        let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        s += "<ssd:SystemStructureDescription";
        attr(&mut s, "xmlns:ssd", NS_SSD);
        attr(&mut s, "xmlns:ssc", NS_SSC);
        attr(&mut s, "xmlns:ssv", NS_SSV);
        attr(&mut s, "xmlns:osp", NS_OSP);
        attr(&mut s, "version", "1.0");
        attr(&mut s, "name", &self.name);
        attr(&mut s, "generationTool", concat!("torsion-ssp ", env!("CARGO_PKG_VERSION")));
        s += ">\n";
        s += "  <ssd:System";
        attr(&mut s, "name", &self.system);
        s += ">\n    <ssd:Elements>\n";
        for c in &self.components {
            s += "      <ssd:Component";
            attr(&mut s, "name", &c.name);
            attr(&mut s, "type", FMU_TYPE);
            attr(&mut s, "source", &c.source);
            s += ">\n";
            if !c.connectors.is_empty() {
                s += "        <ssd:Connectors>\n";
                for k in &c.connectors {
                    s += "          <ssd:Connector";
                    attr(&mut s, "name", &k.name);
                    attr(&mut s, "kind", &k.kind);
                    s += ">";
                    let _ = write!(s, "<ssc:{}", type_name(k.ty));
                    if let Some(u) = &k.unit {
                        attr(&mut s, "unit", u);
                    }
                    s += "/></ssd:Connector>\n";
                }
                s += "        </ssd:Connectors>\n";
            }
            if !c.bindings.is_empty() {
                s += "        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n";
                s += "            <ssd:ParameterValues>\n              <ssv:ParameterSet";
                attr(&mut s, "version", "1.0");
                attr(&mut s, "name", &c.name);
                s += ">\n                <ssv:Parameters>\n";
                for b in &c.bindings {
                    s += "                  <ssv:Parameter";
                    attr(&mut s, "name", &b.name);
                    let _ = write!(s, "><ssv:{}", type_name(b.ty));
                    attr(&mut s, "value", &value_text(b.ty, b.value));
                    s += "/></ssv:Parameter>\n";
                }
                s += "                </ssv:Parameters>\n              </ssv:ParameterSet>\n";
                s += "            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n";
                s += "        </ssd:ParameterBindings>\n";
            }
            let i = &c.interface;
            let interface = i.interface.is_some() || i.solver.is_some() || i.rtol.is_some() || i.atol.is_some();
            let interface = interface || i.max_step.is_some();
            if c.step.is_some() || interface {
                s += "        <ssd:Annotations>\n";
            }
            if let Some(h) = c.step {
                s += "          <ssc:Annotation";
                attr(&mut s, "type", OSP_TYPE);
                s += "><osp:StepSizeHint";
                attr(&mut s, "value", &real(h));
                s += "/></ssc:Annotation>\n";
            }
            if interface {
                s += "          <ssc:Annotation";
                attr(&mut s, "type", TORSION_FMU_TYPE);
                s += "><torsion:Interface";
                attr(&mut s, "xmlns:torsion", NS_TORSION);
                for (name, text) in [("interface", &i.interface), ("solver", &i.solver)] {
                    if let Some(t) = text {
                        attr(&mut s, name, t);
                    }
                }
                for (name, x) in [("rtol", i.rtol), ("atol", i.atol), ("max_step", i.max_step)] {
                    if let Some(x) = x {
                        attr(&mut s, name, &real(x));
                    }
                }
                s += "/></ssc:Annotation>\n";
            }
            if c.step.is_some() || interface {
                s += "        </ssd:Annotations>\n";
            }
            s += "      </ssd:Component>\n";
        }
        s += "    </ssd:Elements>\n";
        if !self.connections.is_empty() {
            s += "    <ssd:Connections>\n";
            for (a, b, c, d) in &self.connections {
                s += "      <ssd:Connection";
                attr(&mut s, "startElement", a);
                attr(&mut s, "startConnector", b);
                attr(&mut s, "endElement", c);
                attr(&mut s, "endConnector", d);
                s += "/>\n";
            }
            s += "    </ssd:Connections>\n";
        }
        if let Some(e) = &self.experiment {
            s += "    <ssd:Annotations>\n      <ssc:Annotation";
            attr(&mut s, "type", TORSION_TYPE);
            s += ">\n        <torsion:Experiment";
            attr(&mut s, "xmlns:torsion", NS_TORSION);
            if let Some(t) = &e.title {
                attr(&mut s, "title", t);
            }
            attr(&mut s, "coupling", &e.coupling);
            attr(&mut s, "every", &e.every.to_string());
            s += ">\n";
            for (p, a) in &e.records {
                s += "          <torsion:Record";
                attr(&mut s, "path", p);
                attr(&mut s, "alias", a);
                s += "/>\n";
            }
            for (t, p, v) in &e.changes {
                s += "          <torsion:Change";
                attr(&mut s, "t", &real(*t));
                attr(&mut s, "path", p);
                attr(&mut s, "value", &real(*v));
                s += "/>\n";
            }
            for (i, m) in &e.rates {
                s += "          <torsion:Rate";
                attr(&mut s, "instance", i);
                attr(&mut s, "m", &m.to_string());
                s += "/>\n";
            }
            s += "        </torsion:Experiment>\n      </ssc:Annotation>\n    </ssd:Annotations>\n";
        }
        s += "  </ssd:System>\n";
        if !self.units.is_empty() {
            s += "  <ssd:Units>\n";
            for (name, base) in &self.units {
                s += "    <ssc:Unit";
                attr(&mut s, "name", name);
                s += "><ssc:BaseUnit";
                for (b, e) in base {
                    attr(&mut s, b, &e.to_string());
                }
                s += "/></ssc:Unit>\n";
            }
            s += "  </ssd:Units>\n";
        }
        s += "  <ssd:DefaultExperiment";
        attr(&mut s, "startTime", &real(self.start_time));
        if let Some(t) = self.stop_time {
            attr(&mut s, "stopTime", &real(t));
        }
        s += ">\n    <ssd:Annotations>\n      <ssc:Annotation";
        attr(&mut s, "type", OSP_TYPE);
        s += "><osp:Algorithm><osp:FixedStepAlgorithm";
        attr(&mut s, "baseStepSize", &real(self.base_step));
        s += "/></osp:Algorithm></ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>\n";
        s += "</ssd:SystemStructureDescription>\n";
        s
    }
}
