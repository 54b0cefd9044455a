//! Integers exact (docs/fmi.md, "Integers"): torsion's values are `f64`, which hold every
//! integer of magnitude up to 2^53 exactly and, beyond it, only some. So:
//!
//! - the range of an integer variable is its C type's true range (Int8 … UInt64), narrowed by
//!   the declared `min` / `max` taken exactly, expressed as `f64` bounds that admit exactly the
//!   `f64` values inside it ([`int_bounds`]: an upper bound that is not an `f64`, such as
//!   `u64::MAX`, becomes the next `f64` above it, open — 2^64 is refused for a UInt64);
//! - a value that would change on its way (an Int64 / UInt64 beyond ±2^53: a start value, a
//!   value the FMU returns, a value a script gives) is refused by name, never rounded
//!   ([`travels_exactly`], and the checks in [`crate::abi`]'s get and set);
//! - an inexact start value of the model description is not sent back: the FMU keeps its own
//!   unless the variable is set ([`crate::VarMap::start_exact`]).
#![forbid(unsafe_code)]

use crate::model::{ModelDesc, ModelVar, ValueKind};
use torsion_fmi_schema::Value;

/// The largest magnitude up to which every integer is an `f64`: 2^53.
pub const EXACT_LIMIT: i128 = 1 << 53;

/// The true range of an integer C type.
pub fn kind_range(k: ValueKind) -> Option<(i128, i128)> {
    Some(match k {
        ValueKind::I8 => (i8::MIN.into(), i8::MAX.into()),
        ValueKind::U8 => (0, u8::MAX.into()),
        ValueKind::I16 => (i16::MIN.into(), i16::MAX.into()),
        ValueKind::U16 => (0, u16::MAX.into()),
        ValueKind::I32 => (i32::MIN.into(), i32::MAX.into()),
        ValueKind::U32 => (0, u32::MAX.into()),
        ValueKind::I64 => (i64::MIN.into(), i64::MAX.into()),
        ValueKind::U64 => (0, u64::MAX.into()),
        ValueKind::F64 | ValueKind::F32 | ValueKind::Bool => return None,
    })
}

/// The FMI 3 name of an integer C type (`Int8` … `UInt64`; FMI 2 `Integer` is `Int32`).
pub fn type_name(k: ValueKind) -> &'static str {
    match k {
        ValueKind::I8 => "Int8",
        ValueKind::U8 => "UInt8",
        ValueKind::I16 => "Int16",
        ValueKind::U16 => "UInt16",
        ValueKind::I32 => "Int32",
        ValueKind::U32 => "UInt32",
        ValueKind::I64 => "Int64",
        ValueKind::U64 => "UInt64",
        ValueKind::F64 => "Float64",
        ValueKind::F32 => "Float32",
        ValueKind::Bool => "Boolean",
    }
}

/// `text` with each `valueReference N` of a failed call preceded by the variable's name
/// (an array's name for its elements), so that a refused value is named.
pub fn name_refs(desc: &ModelDesc, text: &str) -> String {
    const KEY: &str = "valueReference ";
    let mut out = String::with_capacity(text.len() + 16);
    let mut rest = text;
    while let Some(p) = rest.find(KEY) {
        let (head, tail) = rest.split_at(p);
        out.push_str(head);
        let digits = tail[KEY.len()..].bytes().take_while(u8::is_ascii_digit).count();
        let vr: Option<u32> = tail[KEY.len()..KEY.len() + digits].parse().ok();
        let name = vr.and_then(|vr| desc.vars.iter().find(|v| v.vr == vr)).map(|v| match v.element {
            Some(_) => v.name.split_once('[').map_or(v.name.as_str(), |(b, _)| b),
            None => v.name.as_str(),
        });
        if let Some(name) = name {
            out.push_str(&format!("'{name}' ("));
            out.push_str(&tail[..KEY.len() + digits]);
            out.push(')');
        } else {
            out.push_str(&tail[..KEY.len() + digits]);
        }
        rest = &tail[KEY.len() + digits..];
    }
    out.push_str(rest);
    out
}

/// The integer `x` is an `f64` (and comes back from it unchanged).
pub fn int_is_f64(x: i128) -> bool {
    (x as f64) as i128 == x
}

/// An integer value survives the trip through `f64` (non-integers: always true).
pub fn travels_exactly(v: &Value) -> bool {
    match *v {
        Value::Int(x) => int_is_f64(x.into()),
        Value::UInt(x) => int_is_f64(x.into()),
        _ => true,
    }
}

fn exact(v: &Option<Value>) -> Option<i128> {
    match *v {
        Some(Value::Int(x)) => Some(x.into()),
        Some(Value::UInt(x)) => Some(x.into()),
        _ => None,
    }
}

/// `(bound, open)` admitting exactly the `f64` values `x <= m`.
fn upper(m: i128) -> (f64, bool) {
    let f = m as f64;
    match (f as i128).cmp(&m) {
        std::cmp::Ordering::Equal => (f, false),
        std::cmp::Ordering::Greater => (f, true),
        std::cmp::Ordering::Less => (f.next_up(), true),
    }
}

/// `(bound, open)` admitting exactly the `f64` values `x >= m`.
fn lower(m: i128) -> (f64, bool) {
    let f = m as f64;
    match (f as i128).cmp(&m) {
        std::cmp::Ordering::Equal => (f, false),
        std::cmp::Ordering::Less => (f, true),
        std::cmp::Ordering::Greater => (f.next_down(), true),
    }
}

/// `(min, min_open, max, max_open)` of an integer variable (module doc); `None` for the others.
pub fn int_bounds(v: &ModelVar) -> Option<(f64, bool, f64, bool)> {
    let (lo, hi) = kind_range(v.kind)?;
    let lo = exact(&v.min_value).map_or(lo, |m| m.max(lo));
    let hi = exact(&v.max_value).map_or(hi, |m| m.min(hi));
    let (min, min_open) = lower(lo);
    let (max, max_open) = upper(hi);
    Some((min, min_open, max, max_open))
}

/// The words of a refused integer: `x` is not exactly an `f64`.
pub fn inexact_text(x: i128) -> String {
    format!(
        "{x} cannot travel exactly: torsion's values are f64, which hold every integer in [-{EXACT_LIMIT}, {EXACT_LIMIT}] \
         (±2^53) but not this one (it would become {})",
        (x as f64) as i128
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use torsion_fmi_schema::{Causality, Variability};

    fn var(kind: ValueKind, min: Option<Value>, max: Option<Value>) -> ModelVar {
        ModelVar {
            name: "n".into(),
            vr: 0,
            kind,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: None,
            start: None,
            start_value: None,
            element: None,
            min: None,
            max: None,
            min_value: min,
            max_value: max,
            unit: String::new(),
            description: String::new(),
        }
    }

    fn admits(b: (f64, bool, f64, bool), x: f64) -> bool {
        let (lo, lo_open, hi, hi_open) = b;
        (if lo_open { x > lo } else { x >= lo }) && (if hi_open { x < hi } else { x <= hi })
    }

    /// Every integer type's bounds admit its extreme values and refuse the next integer beyond,
    /// as far as f64 can tell them apart: 2^64 is refused for a UInt64, 2^63 for an Int64.
    #[test]
    fn integer_bounds_are_the_true_bounds_of_each_type() {
        use ValueKind::*;
        for k in [I8, U8, I16, U16, I32, U32] {
            let (lo, hi) = kind_range(k).unwrap();
            let b = int_bounds(&var(k, None, None)).unwrap();
            assert!(admits(b, lo as f64) && admits(b, hi as f64), "{k:?}");
            assert!(!admits(b, (lo - 1) as f64) && !admits(b, (hi + 1) as f64), "{k:?}");
        }
        let u = int_bounds(&var(U64, None, None)).unwrap();
        assert!(!admits(u, 18446744073709551616.0), "2^64 is refused for a UInt64");
        assert!(admits(u, 18446744073709549568.0), "the largest f64 below 2^64 is a UInt64");
        assert!(!admits(u, -1.0));
        let i = int_bounds(&var(I64, None, None)).unwrap();
        assert!(!admits(i, 9223372036854775808.0), "2^63 is refused for an Int64");
        assert!(admits(i, -9223372036854775808.0), "-2^63 is an Int64");
        // declared bounds are taken exactly: max = 2^53 + 1 (not an f64) admits 2^53, refuses 2^53 + 2
        let d = int_bounds(&var(I64, Some(Value::Int(-3)), Some(Value::Int((1 << 53) + 1)))).unwrap();
        assert!(admits(d, 9007199254740992.0) && !admits(d, 9007199254740994.0) && !admits(d, -4.0));
    }

    #[test]
    fn integers_beyond_two_to_the_53_do_not_travel_exactly() {
        assert!(travels_exactly(&Value::Int(1 << 53)));
        assert!(!travels_exactly(&Value::Int((1 << 53) + 1)));
        assert!(travels_exactly(&Value::UInt(1 << 60)), "a power of two is an f64");
        assert!(!travels_exactly(&Value::UInt(u64::MAX)));
        assert!(inexact_text((1 << 53) + 1).contains("9007199254740993"));
    }
}
