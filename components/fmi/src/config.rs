//! `resources/torsion.json`: what the generic binary needs to build the block of an FMU.
//!
//! ```json
//! { "format": "torsion-fmu", "version": 1, "kind": "TwoMass", "guid": "{...}",
//!   "generator": "torsion-fmi 0.1.0",
//!   "args": { "table": { "table": [[0.0, 0.0], [1.0, 2.0]] } },
//!   "values": [["Ks", 0.6126], ["b", 0.001]] }
//! ```
//!
//! `args` are the block kind's structural arguments (`num`, `table`, `text`, or
//! `resource`: a file shipped in the FMU's `resources/` folder, passed to the
//! block as its absolute path). `values` are the baked parameter (and input
//! start) values, applied by name right after construction, in order; they are
//! also the `start` values of `modelDescription.xml`. Numbers are written by
//! `serde_json` in shortest round-trip form and read back exactly.
#![forbid(unsafe_code)]

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use torsion_blocks::{Arg, Args};
use torsion_core::Instance;

/// Format tag of `torsion.json`.
pub const FORMAT: &str = "torsion-fmu";
/// Version of the `torsion.json` layout.
pub const VERSION: u32 = 1;
/// `generationTool` / `generator` text.
pub const GENERATOR: &str = concat!("torsion-fmi ", env!("CARGO_PKG_VERSION"));

/// A structural argument as stored in `torsion.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArgValue {
    /// A number ([`Arg::Num`]).
    Num(f64),
    /// `(x, y)` rows ([`Arg::Table`]).
    Table(Vec<(f64, f64)>),
    /// A text ([`Arg::Text`]).
    Text(String),
    /// A file name inside the FMU's `resources/` folder.
    Resource(String),
}

/// Content of `resources/torsion.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FmuConfig {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// The block kind ([`torsion_blocks::create`]).
    pub kind: String,
    /// The FMI 2.0 `guid` / FMI 3.0 `instantiationToken`: [`guid_of`] the other fields.
    pub guid: String,
    /// [`GENERATOR`] of the exporter that wrote it.
    pub generator: String,
    /// Structural arguments by name.
    pub args: BTreeMap<String, ArgValue>,
    /// Baked values `(variable name, value)`, applied in order.
    pub values: Vec<(String, f64)>,
}

impl FmuConfig {
    /// A configuration with its GUID computed from everything else.
    pub fn new(kind: &str, args: BTreeMap<String, ArgValue>, values: Vec<(String, f64)>) -> Self {
        let mut cfg = FmuConfig {
            format: FORMAT.into(),
            version: VERSION,
            kind: kind.into(),
            guid: String::new(),
            generator: GENERATOR.into(),
            args,
            values,
        };
        cfg.guid = guid_of(&cfg);
        cfg
    }

    /// Parse and check format and version.
    pub fn from_json(text: &str) -> Result<Self, String> {
        let cfg: FmuConfig =
            serde_json::from_str(text).map_err(|e| format!("resources/torsion.json is not valid: {e}"))?;
        if cfg.format != FORMAT || cfg.version != VERSION {
            return Err(format!(
                "resources/torsion.json has format '{}' version {}, this binary reads '{FORMAT}' version {VERSION}",
                cfg.format, cfg.version
            ));
        }
        Ok(cfg)
    }

    /// The pretty-printed JSON of `resources/torsion.json`.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("FmuConfig serializes")
    }

    /// Structural arguments for [`torsion_blocks::create`]; `resource` files resolve inside `resources`.
    pub fn block_args(&self, resources: Option<&Path>) -> Result<Args, String> {
        let mut args = Args::new();
        for (name, a) in &self.args {
            let arg = match a {
                ArgValue::Num(x) => Arg::Num(*x),
                ArgValue::Table(t) => Arg::Table(t.clone()),
                ArgValue::Text(s) => Arg::Text(s.clone()),
                ArgValue::Resource(file) => {
                    let dir = resources.ok_or_else(|| {
                        format!("structural argument '{name}' is the resource file '{file}', but no resource location was given")
                    })?;
                    Arg::Text(dir.join(file).to_string_lossy().into_owned())
                }
            };
            args.insert(name.clone(), arg);
        }
        Ok(args)
    }

    /// Construct the block, wrap it into an [`Instance`] named `name` and apply the baked values.
    pub fn instance(&self, name: &str, resources: Option<&Path>) -> Result<Instance, String> {
        let args = self.block_args(resources)?;
        let block = torsion_blocks::create(&self.kind, &args).map_err(|e| e.to_string())?;
        let mut inst = Instance::new(name, block);
        self.apply_values(&mut inst)?;
        Ok(inst)
    }

    /// Set the baked values (after instantiation and after a reset).
    pub fn apply_values(&self, inst: &mut Instance) -> Result<(), String> {
        for (n, x) in &self.values {
            inst.set(n, *x).map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

/// Deterministic GUID: a 128-bit FNV-1a hash of the configuration (GUID field empty),
/// formatted as a version-5-style UUID in braces.
pub fn guid_of(cfg: &FmuConfig) -> String {
    let mut c = cfg.clone();
    c.guid.clear();
    let text = serde_json::to_string(&c).expect("FmuConfig serializes");
    let h = torsion_core::fnv1a128(text.as_bytes());
    let mut b = h.to_be_bytes();
    b[6] = (b[6] & 0x0f) | 0x50; // version 5 (name-based)
    b[8] = (b[8] & 0x3f) | 0x80; // RFC 4122 variant
    let hex: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!("{{{}-{}-{}-{}-{}}}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guid_is_deterministic_and_depends_on_every_field() {
        let a = FmuConfig::new("TwoMass", BTreeMap::new(), vec![("Ks".into(), 0.6)]);
        let b = FmuConfig::new("TwoMass", BTreeMap::new(), vec![("Ks".into(), 0.6)]);
        let c = FmuConfig::new("TwoMass", BTreeMap::new(), vec![("Ks".into(), 0.6000000000000001)]);
        assert_eq!(a.guid, b.guid);
        assert_ne!(a.guid, c.guid);
        assert_eq!(a.guid.len(), 38);
        assert_eq!(&a.guid[15..16], "5");
    }

    #[test]
    fn json_round_trips_exactly() {
        let mut args = BTreeMap::new();
        args.insert("table".to_string(), ArgValue::Table(vec![(0.0, 0.1), (0.3, 1.0 / 3.0)]));
        let a = FmuConfig::new("Table", args, vec![("x".into(), std::f64::consts::PI), ("y".into(), f64::MAX)]);
        let back = FmuConfig::from_json(&a.to_json()).unwrap();
        assert_eq!(a, back);
        assert!(FmuConfig::from_json("{}").unwrap_err().contains("not valid"));
    }
}
