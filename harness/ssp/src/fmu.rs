//! What the SSP code needs of an FMU: its variables (modelDescription.xml) and, for
//! torsion's own FMUs, `resources/torsion.json`.

use crate::error::Error;
use std::io::{Cursor, Read};
use torsion_core::{Causality, VarType};
use torsion_fmi::config::FmuConfig;
use torsion_fmi_schema as schema;

/// One `ScalarVariable` of an FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct FmuVar {
    /// Variable name (the SSD connector or binding name).
    pub name: String,
    /// Parameter, input, output or local.
    pub causality: Causality,
    /// Real, Integer or Boolean.
    pub ty: VarType,
    /// Unit name from the model description, if any.
    pub unit: Option<String>,
    /// An output or local whose start value may be bound (FMI `initial="exact"` or `"approx"`).
    pub start_settable: bool,
}

impl FmuVar {
    /// The variables a torsion block's FMU has: its variable table, in order.
    pub fn of_block(spec: &torsion_core::BlockSpec) -> Vec<FmuVar> {
        spec.vars
            .iter()
            .map(|v| FmuVar {
                name: v.name.to_string(),
                causality: v.causality,
                ty: v.ty,
                unit: (!v.unit.is_empty()).then(|| v.unit.to_string()),
                start_settable: v.initial != torsion_core::Initial::Calculated,
            })
            .collect()
    }
}

/// The bytes of entry `name` of the zip `bytes`, `None` if it has no such entry.
pub fn entry(bytes: &[u8], file: &str, name: &str) -> Result<Option<Vec<u8>>, Error> {
    use torsion_core::output::{MAX_ARCHIVE_ENTRIES, MAX_ENTRY_BYTES};
    let mut z = zip::ZipArchive::new(Cursor::new(bytes)).map_err(|e| Error::at(file, "(archive)", zip_error(&e)))?;
    if z.len() > MAX_ARCHIVE_ENTRIES {
        return Err(Error::at(
            file,
            "(archive)",
            format!("{} entries, more than the limit of {MAX_ARCHIVE_ENTRIES} entries per archive", z.len()),
        ));
    }
    let mut e = match z.by_name(name) {
        Ok(e) => e,
        Err(_) => return Ok(None),
    };
    let too_big = |n: u64| {
        Error::at(
            file,
            name,
            format!("{n} bytes uncompressed, more than the limit of {MAX_ENTRY_BYTES} bytes per entry"),
        )
    };
    if e.size() > MAX_ENTRY_BYTES {
        return Err(too_big(e.size()));
    }
    let mut out = Vec::with_capacity(e.size() as usize);
    (&mut e)
        .take(MAX_ENTRY_BYTES + 1)
        .read_to_end(&mut out)
        .map_err(|x| Error::at(file, name, format!("cannot read: {}", io_zip_error(&x))))?;
    if out.len() as u64 > MAX_ENTRY_BYTES {
        return Err(too_big(out.len() as u64));
    }
    Ok(Some(out))
}

/// A zip error in words: a truncated or damaged archive says so (not "i/o error").
pub(crate) fn zip_error(e: &zip::result::ZipError) -> String {
    match e {
        zip::result::ZipError::Io(x) => format!("not a zip file, or a truncated one: {}", io_zip_error(x)),
        e => format!("not a zip file, or a damaged one: {e}"),
    }
}

/// An I/O error while unpacking: an unexpected end is a truncated archive.
pub(crate) fn io_zip_error(e: &std::io::Error) -> String {
    if e.kind() == std::io::ErrorKind::UnexpectedEof {
        format!("the archive is truncated ({e})")
    } else if e.kind() == std::io::ErrorKind::InvalidData {
        format!("the archive is damaged ({e})")
    } else {
        e.to_string()
    }
}

/// The variables of the FMU `bytes` (named `file` in errors), read by the one model-description
/// reader ([`torsion_fmi_schema::read_from`], bounded): the FMI 2 and FMI 3 scalars of types torsion
/// connects (Real / Float32 / Float64, the integer types and Enumeration, Boolean); String, Binary,
/// Clock and array variables are left out.
pub fn fmu_variables(bytes: &[u8], file: &str) -> Result<Vec<FmuVar>, Error> {
    let md = entry(bytes, file, "modelDescription.xml")?
        .ok_or_else(|| Error::at(file, "modelDescription.xml", "the FMU has no modelDescription.xml"))?;
    let md = schema::read_from(md.as_slice(), &schema::ReadOptions::default()).map_err(|e| {
        let element = if e.line > 0 {
            format!("modelDescription.xml:{}:{}", e.line, e.column)
        } else {
            "modelDescription.xml".into()
        };
        Error::at(file, element, e.kind.to_string())
    })?;
    let mut vars = Vec::new();
    for v in md.variables.iter().filter(|v| !v.is_array()) {
        let causality = match v.causality {
            schema::Causality::Parameter
            | schema::Causality::CalculatedParameter
            | schema::Causality::StructuralParameter => Causality::Parameter,
            schema::Causality::Input => Causality::Input,
            schema::Causality::Output => Causality::Output,
            _ => Causality::Local,
        };
        let ty = match v.ty {
            t if t.is_float() => VarType::Real,
            t if t.is_integer() => VarType::Integer,
            schema::VarType::Boolean => VarType::Boolean,
            _ => continue,
        };
        let declared = v.declared_type.as_deref().and_then(|t| md.type_def(t));
        let unit = v.attrs.unit.clone().or_else(|| declared.and_then(|t| t.attrs.unit.clone()));
        let start_settable = matches!(causality, Causality::Output | Causality::Local)
            && v.variability() != schema::Variability::Constant
            && matches!(v.initial, Some(schema::Initial::Exact | schema::Initial::Approx));
        vars.push(FmuVar { name: v.name.clone(), causality, ty, unit, start_settable });
    }
    Ok(vars)
}

/// `resources/torsion.json` of a torsion FMU, `None` for any other FMU.
pub fn torsion_config(bytes: &[u8], file: &str) -> Result<Option<FmuConfig>, Error> {
    match entry(bytes, file, "resources/torsion.json")? {
        None => Ok(None),
        Some(b) => {
            let text = String::from_utf8_lossy(&b);
            FmuConfig::from_json(&text).map(Some).map_err(|e| Error::at(file, "resources/torsion.json", e))
        }
    }
}
