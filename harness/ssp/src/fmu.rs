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

/// The bytes of entry `name` of the zip `bytes`, `None` if it has no such entry (at most
/// [`torsion_core::output::MAX_ENTRY_BYTES`]).
pub fn entry(bytes: &[u8], file: &str, name: &str) -> Result<Option<Vec<u8>>, Error> {
    entry_bounded(bytes, file, name, torsion_core::output::MAX_ENTRY_BYTES, "per entry")
}

/// [`entry`] bounded at `limit` bytes (`what` names the bound in the error, e.g. `per entry`),
/// declared and while unpacking: no more than `limit + 1` bytes are ever unpacked.
pub fn entry_bounded(bytes: &[u8], file: &str, name: &str, limit: u64, what: &str) -> Result<Option<Vec<u8>>, Error> {
    use torsion_core::output::MAX_ARCHIVE_ENTRIES;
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
    let too_big =
        |n: u64| Error::at(file, name, format!("{n} bytes uncompressed, more than the limit of {limit} bytes {what}"));
    if e.size() > limit {
        return Err(too_big(e.size()));
    }
    let mut out = Vec::with_capacity(e.size() as usize);
    (&mut e)
        .take(limit + 1)
        .read_to_end(&mut out)
        .map_err(|x| Error::at(file, name, format!("cannot read: {}", io_zip_error(&x))))?;
    if out.len() as u64 > limit {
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
/// reader ([`torsion_fmi_schema::read_from`]) under its one bound ([`torsion_fmi_schema::MAX_BYTES`],
/// applied while the entry is unpacked): the FMI 2 and FMI 3 variables of types torsion connects
/// (Real / Float32 / Float64, the integer types and Enumeration, Boolean), an FMI 3 array as one
/// variable per element named as the importer names them (`x[1]`, `A[1,2]`:
/// [`torsion_fmi_schema::arrays`]); String, Binary and Clock variables, and arrays the importer
/// cannot use, are left out.
pub fn fmu_variables(bytes: &[u8], file: &str) -> Result<Vec<FmuVar>, Error> {
    let opts = schema::ReadOptions::default();
    let md = entry_bounded(bytes, file, "modelDescription.xml", opts.max_bytes, "for a modelDescription.xml")?
        .ok_or_else(|| Error::at(file, "modelDescription.xml", "the FMU has no modelDescription.xml"))?;
    let md = schema::read_from(md.as_slice(), &opts).map_err(|e| {
        let element = if e.line > 0 {
            format!("modelDescription.xml:{}:{}", e.line, e.column)
        } else {
            "modelDescription.xml".into()
        };
        Error::at(file, element, e.kind.to_string())
    })?;
    let by_vr = schema::arrays::by_value_reference(&md.variables);
    let mut vars = Vec::new();
    for v in &md.variables {
        let Ok((ext, n)) = schema::arrays::shape(v, &by_vr) else {
            continue;
        };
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
        if v.is_array() {
            for k in 0..n {
                let name = schema::arrays::element_name(&v.name, &ext, k);
                vars.push(FmuVar { name, causality, ty, unit: unit.clone(), start_settable });
            }
        } else {
            vars.push(FmuVar { name: v.name.clone(), causality, ty, unit, start_settable });
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn zip_of(name: &str, body: &[u8]) -> Vec<u8> {
        let mut w = zip::ZipWriter::new(Cursor::new(Vec::new()));
        w.start_file(name, zip::write::SimpleFileOptions::default()).unwrap();
        w.write_all(body).unwrap();
        w.finish().unwrap().into_inner()
    }

    #[test]
    fn an_entry_over_its_bound_is_refused_with_the_bound_and_a_model_description_has_the_readers_bound() {
        let z = zip_of("modelDescription.xml", &vec![b' '; 10_000]);
        let e = entry_bounded(&z, "m.fmu", "modelDescription.xml", 1000, "for a modelDescription.xml").unwrap_err();
        let e = e.to_string();
        assert!(
            e.contains("m.fmu")
                && e.contains("10000 bytes uncompressed, more than the limit of 1000 bytes for a modelDescription.xml"),
            "{e}"
        );
        assert_eq!(entry_bounded(&z, "m.fmu", "modelDescription.xml", 10_000, "x").unwrap().unwrap().len(), 10_000);
        assert!(entry(&z, "m.fmu", "other").unwrap().is_none());
        // the reader's bound is the one bound of fmu_variables: below it, the text is parsed
        let e = fmu_variables(&z, "m.fmu").unwrap_err().to_string();
        assert!(e.contains("modelDescription.xml") && !e.contains("more than the limit"), "{e}");
        assert!(
            schema::ReadOptions::default().max_bytes == schema::MAX_BYTES
                && schema::MAX_BYTES < torsion_core::output::MAX_ENTRY_BYTES
        );
    }
}
