//! FMU states (`fmi2FMUstate` / `fmi3FMUState`): the owned copy of an instance
//! and its serialized form, with every check a restore needs.
//!
//! Serialized form (JSON, every `f64` as its IEEE bit pattern, so exact and NaN-safe):
//!
//! ```json
//! { "format": "torsion-fmustate", "version": 2, "fmi": 3, "guid": "{...}", "kind": "TwoMass",
//!   "state": "StepComplete", "t_start": ..., "phase": "Stepping", "t0": ..., "time": ...,
//!   "configured": true, "values": [...], "internal": [...], "checksum": "89ab..." }
//! ```
//!
//! `checksum` is the 64-bit FNV-1a hash (16 hex digits) of the same JSON with
//! `checksum` empty. [`SavedState::from_bytes`] checks format, version and checksum;
//! [`check_against`] checks a state against the instance it is restored into:
//! the FMI version, kind and GUID of the FMU that saved it (each mismatch named),
//! the number of values, every parameter and input inside its declared range,
//! every output and local finite (unless the state is `Error`), integers whole
//! and booleans 0/1, the block's internal state finite, times finite with
//! `t0 <= time`, and a slave state that fits the instance phase.
//! [`crate::slave::Slave::restore`] then restores atomically (a block that
//! rejects the state leaves the instance as it was).

use crate::slave::{FmiVersion, State};
use serde::{Deserialize, Serialize};
use torsion_core::{BlockSpec, Causality, Phase, Snapshot, VarType};

/// Format tag of serialized FMU states.
pub const STATE_FORMAT: &str = "torsion-fmustate";
/// Version of the serialized layout (2: FMI version field and checksum).
pub const STATE_VERSION: u32 = 2;

/// An FMU state: the instance snapshot plus the slave's own data.
#[derive(Debug, Clone, PartialEq)]
pub struct SavedState {
    /// The FMI version of the instance that saved it.
    pub api: FmiVersion,
    /// GUID / instantiationToken of the FMU that saved it.
    pub guid: String,
    /// The slave state when saved.
    pub state: State,
    /// [`crate::slave::Slave::t_start`] when saved.
    pub t_start: f64,
    /// The instance: phase, times, variable values, internal block state.
    pub snapshot: Snapshot,
}

#[derive(Serialize, Deserialize)]
struct SerialState {
    format: String,
    version: u32,
    fmi: u32,
    guid: String,
    kind: String,
    state: State,
    t_start: u64,
    phase: Phase,
    t0: u64,
    time: u64,
    configured: bool,
    values: Vec<u64>,
    internal: Vec<u64>,
    checksum: String,
}

pub use torsion_core::fnv1a64;

fn checksum_of(s: &SerialState) -> Result<String, String> {
    let mut c = serde_json::to_value(s).map_err(|e| e.to_string())?;
    c["checksum"] = serde_json::Value::String(String::new());
    let text = serde_json::to_vec(&c).map_err(|e| e.to_string())?;
    Ok(format!("{:016x}", fnv1a64(&text)))
}

/// Recompute the checksum of a serialized state parsed into `v` and edited
/// (for tests and tools that craft states; the binary still checks the content).
pub fn reseal(v: &mut serde_json::Value) -> Vec<u8> {
    v["checksum"] = serde_json::Value::String(String::new());
    let sum = format!("{:016x}", fnv1a64(&serde_json::to_vec(v).unwrap_or_default()));
    v["checksum"] = serde_json::Value::String(sum);
    serde_json::to_vec(v).unwrap_or_default()
}

impl SavedState {
    /// The serialized bytes (see the module documentation).
    pub fn to_bytes(&self) -> Vec<u8> {
        let s = &self.snapshot;
        let mut ser = SerialState {
            format: STATE_FORMAT.into(),
            version: STATE_VERSION,
            fmi: self.api.version(),
            guid: self.guid.clone(),
            kind: s.kind.clone(),
            state: self.state,
            t_start: self.t_start.to_bits(),
            phase: s.phase,
            t0: s.t0.to_bits(),
            time: s.time.to_bits(),
            configured: s.configured,
            values: s.values.iter().map(|x| x.to_bits()).collect(),
            internal: s.internal.iter().map(|x| x.to_bits()).collect(),
            checksum: String::new(),
        };
        ser.checksum = checksum_of(&ser).unwrap_or_default();
        serde_json::to_vec(&ser).unwrap_or_default()
    }

    /// Parse serialized bytes; checks format, version and checksum (not the content: [`check_against`]).
    pub fn from_bytes(b: &[u8]) -> Result<Self, String> {
        let s: SerialState = serde_json::from_slice(b)
            .map_err(|e| format!("the bytes are not a serialized torsion FMU state ({} bytes): {e}", b.len()))?;
        if s.format != STATE_FORMAT || s.version != STATE_VERSION {
            return Err(format!(
                "serialized FMU state has format '{}' version {}, this binary reads '{STATE_FORMAT}' version {STATE_VERSION}",
                s.format, s.version
            ));
        }
        let sum = checksum_of(&s)?;
        if sum != s.checksum {
            return Err(format!(
                "the serialized FMU state is corrupt: its checksum is '{}' but its content hashes to '{sum}'",
                s.checksum
            ));
        }
        let api = FmiVersion::from_number(s.fmi).map_err(|e| format!("serialized FMU state: {e}"))?;
        let f = |v: &[u64]| v.iter().map(|&x| f64::from_bits(x)).collect::<Vec<_>>();
        Ok(SavedState {
            api,
            guid: s.guid,
            state: s.state,
            t_start: f64::from_bits(s.t_start),
            snapshot: Snapshot {
                kind: s.kind,
                values: f(&s.values),
                internal: f(&s.internal),
                phase: s.phase,
                t0: f64::from_bits(s.t0),
                time: f64::from_bits(s.time),
                configured: s.configured,
            },
        })
    }
}

/// The instance phase a slave state belongs to (`Error` fits any phase).
fn phase_fits(state: State, phase: Phase) -> bool {
    match state {
        State::Instantiated => phase == Phase::Instantiated,
        State::InitializationMode => phase == Phase::Initialization,
        State::StepComplete => phase == Phase::Stepping,
        State::Terminated => phase == Phase::Terminated,
        State::Error => true,
    }
}

/// Check `s` against the FMU it is restored into (version `api`, `kind`, `guid`, variable table `spec`).
pub fn check_against(s: &SavedState, api: FmiVersion, kind: &str, guid: &str, spec: &BlockSpec) -> Result<(), String> {
    let snap = &s.snapshot;
    if snap.kind != kind {
        return Err(format!(
            "the FMU state was saved by an FMU of kind {} (GUID {}); this FMU is a {kind} (GUID {guid}): \
             a state can only be restored into the FMU that saved it",
            snap.kind, s.guid
        ));
    }
    if s.guid != guid {
        return Err(format!(
            "the FMU state was saved by another {kind} FMU with other baked settings (GUID {}); this one has GUID {guid}",
            s.guid
        ));
    }
    if s.api != api {
        return Err(format!(
            "the FMU state was saved by an FMI {} instance; this is an FMI {} instance",
            s.api.label(),
            api.label()
        ));
    }
    if snap.values.len() != spec.vars.len() {
        return Err(format!(
            "the FMU state holds {} values, a {kind} has {} variables",
            snap.values.len(),
            spec.vars.len()
        ));
    }
    for (v, &x) in spec.vars.iter().zip(&snap.values) {
        let same_as_start = x.to_bits() == v.start.to_bits();
        let ok = match v.causality {
            Causality::Parameter | Causality::Input => v.admits(x) || same_as_start,
            Causality::Output | Causality::Local => {
                let typed = match v.ty {
                    VarType::Real => true,
                    VarType::Integer => x.fract() == 0.0 && x.abs() <= i32::MAX as f64,
                    VarType::Boolean => x == 0.0 || x == 1.0,
                };
                (x.is_finite() && typed) || same_as_start || s.state == State::Error
            }
        };
        if !ok {
            let allowed = match v.causality {
                Causality::Parameter | Causality::Input => v.range_text(),
                _ => format!("a finite {:?} value", v.ty),
            };
            return Err(format!("the FMU state holds {} = {x}, which is out of range: allowed {allowed}", v.name));
        }
    }
    if let Some(i) = snap.internal.iter().position(|x| !x.is_finite()) {
        return Err(format!("the FMU state's internal block state {i} is {}, not finite", snap.internal[i]));
    }
    for (name, t) in [("t_start", s.t_start), ("t0", snap.t0), ("time", snap.time)] {
        if !t.is_finite() {
            return Err(format!("the FMU state holds {name} = {t}, not finite"));
        }
    }
    if snap.time < snap.t0 {
        return Err(format!("the FMU state holds time = {} before its start time t0 = {}", snap.time, snap.t0));
    }
    if !phase_fits(s.state, snap.phase) || (snap.phase == Phase::Failed && s.state != State::Error) {
        return Err(format!(
            "the FMU state is inconsistent: slave state {} with instance phase {:?}",
            s.state.label(api),
            snap.phase
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> SavedState {
        SavedState {
            api: FmiVersion::Fmi3,
            guid: "{g}".into(),
            state: State::StepComplete,
            t_start: 0.0,
            snapshot: Snapshot {
                kind: "Saturation".into(),
                values: vec![-1.0, 2.0, 0.5, 0.5],
                internal: vec![],
                phase: Phase::Stepping,
                t0: 0.0,
                time: 0.25,
                configured: true,
            },
        }
    }

    #[test]
    fn bytes_round_trip_and_any_flipped_digit_breaks_the_checksum() {
        let s = sample();
        let b = s.to_bytes();
        assert_eq!(SavedState::from_bytes(&b).unwrap(), s);
        let text = String::from_utf8(b).unwrap();
        // change one value's bit pattern (0.5 = 4602678819172646912) by one digit
        let bad = text.replacen("4602678819172646912", "4602678819172646913", 1);
        assert_ne!(bad, text);
        let e = SavedState::from_bytes(bad.as_bytes()).unwrap_err();
        assert!(e.contains("corrupt") && e.contains("checksum"), "{e}");
        let e = SavedState::from_bytes(text.replace("\"version\":2", "\"version\":1").as_bytes()).unwrap_err();
        assert!(e.contains("version 1") && e.contains("version 2"), "{e}");
        let e = SavedState::from_bytes(b"\x00\x01garbage").unwrap_err();
        assert!(e.contains("not a serialized torsion FMU state"), "{e}");
    }
}
