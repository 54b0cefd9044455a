//! The FMI version and the status of an FMI call.

/// An FMI major version: of a model description, of an exported FMU, of the function set an instance was created with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub enum FmiVersion {
    /// FMI 2.0 (`fmiVersion="2.x"`, the `fmi2*` functions).
    #[default]
    Fmi2,
    /// FMI 3.0 (`fmiVersion="3.x"`, the `fmi3*` functions).
    Fmi3,
}

impl FmiVersion {
    /// `2` or `3`.
    pub fn version(self) -> u32 {
        match self {
            FmiVersion::Fmi2 => 2,
            FmiVersion::Fmi3 => 3,
        }
    }
    /// `2` → FMI 2.0, `3` → FMI 3.0; anything else is an error naming the allowed values.
    pub fn from_number(v: u32) -> Result<FmiVersion, String> {
        match v {
            2 => Ok(FmiVersion::Fmi2),
            3 => Ok(FmiVersion::Fmi3),
            _ => Err(format!("FMI version {v} is not supported; allowed: 2 (FMI 2.0) or 3 (FMI 3.0)")),
        }
    }
    /// The version of an `fmiVersion` attribute: `2.x` or `3.x` (`None` for any other text).
    pub fn from_attribute(text: &str) -> Option<FmiVersion> {
        if text.starts_with("2.") {
            Some(FmiVersion::Fmi2)
        } else if text.starts_with("3.") {
            Some(FmiVersion::Fmi3)
        } else {
            None
        }
    }
    /// `"2.0"` or `"3.0"` (the `fmiVersion` this crate writes).
    pub fn label(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => "2.0",
            FmiVersion::Fmi3 => "3.0",
        }
    }
    /// The root attribute holding the instance token: `guid` (FMI 2) or `instantiationToken` (FMI 3).
    pub fn token_attribute(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => "guid",
            FmiVersion::Fmi3 => "instantiationToken",
        }
    }
}

/// Status of an FMI call: `fmi2Status` (0 OK … 5 Pending) and `fmi3Status` (0 OK … 4 Fatal).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Status {
    /// `fmi2OK` / `fmi3OK` (0).
    Ok,
    /// `fmi2Warning` / `fmi3Warning` (1): the call succeeded.
    Warning,
    /// `fmi2Discard` / `fmi3Discard` (2).
    Discard,
    /// `fmi2Error` / `fmi3Error` (3).
    Error,
    /// `fmi2Fatal` / `fmi3Fatal` (4): no further call to the instance is allowed.
    Fatal,
    /// `fmi2Pending` (5, FMI 2 only): an asynchronous `fmi2DoStep` is running.
    Pending,
    /// A value outside the enumeration.
    Unknown(i32),
}

impl Status {
    /// The status of the C value `s` (`fmi2Status` / `fmi3Status` are C enums, i.e. `int`).
    pub fn from_c(s: i32) -> Status {
        match s {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            x => Status::Unknown(x),
        }
    }
    /// The C value (`Unknown(x)` → `x`).
    pub fn to_c(self) -> i32 {
        match self {
            Status::Ok => 0,
            Status::Warning => 1,
            Status::Discard => 2,
            Status::Error => 3,
            Status::Fatal => 4,
            Status::Pending => 5,
            Status::Unknown(x) => x,
        }
    }
    /// `OK` and `Warning`: the call did what was asked.
    pub fn is_success(self) -> bool {
        matches!(self, Status::Ok | Status::Warning)
    }
    /// The C enumerator's name in FMI `version` (`fmi2Discard`, `fmi3OK`, …; `status 7` if unknown).
    pub fn name(self, version: FmiVersion) -> String {
        let p = match version {
            FmiVersion::Fmi2 => "fmi2",
            FmiVersion::Fmi3 => "fmi3",
        };
        match self {
            Status::Ok => format!("{p}OK"),
            Status::Warning => format!("{p}Warning"),
            Status::Discard => format!("{p}Discard"),
            Status::Error => format!("{p}Error"),
            Status::Fatal => format!("{p}Fatal"),
            Status::Pending => format!("{p}Pending"),
            Status::Unknown(x) => format!("status {x}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_and_statuses_round_trip_their_numbers() {
        for v in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
            assert_eq!(FmiVersion::from_number(v.version()), Ok(v));
            assert_eq!(FmiVersion::from_attribute(v.label()), Some(v));
        }
        assert!(FmiVersion::from_number(1).unwrap_err().contains("allowed: 2 (FMI 2.0) or 3 (FMI 3.0)"));
        assert_eq!(FmiVersion::from_attribute("1.0"), None);
        for c in -1..7 {
            assert_eq!(Status::from_c(c).to_c(), c);
        }
        assert_eq!(Status::from_c(2).name(FmiVersion::Fmi3), "fmi3Discard");
        assert!(Status::Warning.is_success() && !Status::Discard.is_success());
    }
}
