//! Plain data of the design math: the controller kinds of 000 Fig. 2, their gains, the candidates of a
//! characteristic-ratio assignment and the first violated Routh–Hurwitz condition.
//!
//! This module imports nothing else of the crate: [`crate::error`] carries these types in its variants, and
//! every math module uses both.

use serde::{Deserialize, Serialize};
use std::fmt;
use torsion_core::Num;

/// The three controller kinds of 000 Fig. 2: the one name of a kind in the design math, the blocks
/// (`torsion-blocks` implements its control law for this type) and the scripts. [`Controller::kind`] is the
/// block kind in the registry (`"IP"`, `"MIP"`, `"MIPD"`), and [`str::parse`] reads it back; [`fmt::Display`]
/// prints the paper's name (`IP`, `m-IP`, `m-IPD`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Controller {
    /// IP: `u = K_i/s (r − ω) − K_p ω` (Fig. 2(a)).
    Ip,
    /// m-IP: IP output through `1/(T_d s + 1)` (Fig. 2(b)).
    Mip,
    /// m-IPD: IP + D (`−K_d s ω`) output through `1/(T_d s + 1)` (Fig. 2(c)).
    Mipd,
}

impl Controller {
    /// The three kinds, in the order of 000 Fig. 2.
    pub const ALL: [Controller; 3] = [Controller::Ip, Controller::Mip, Controller::Mipd];
    /// The block kind in the registry of `torsion-blocks`: `"IP"`, `"MIP"` or `"MIPD"`.
    pub const fn kind(self) -> &'static str {
        match self {
            Controller::Ip => "IP",
            Controller::Mip => "MIP",
            Controller::Mipd => "MIPD",
        }
    }
    /// The gains this controller has.
    pub fn gains(self) -> &'static [Gain] {
        match self {
            Controller::Ip => &[Gain::Kp, Gain::Ki],
            Controller::Mip => &[Gain::Kp, Gain::Ki, Gain::Td],
            Controller::Mipd => &[Gain::Kp, Gain::Ki, Gain::Kd, Gain::Td],
        }
    }
    /// Names of its gains, comma-separated, e.g. `K_p*, K_i*`.
    pub fn gain_names(self) -> String {
        self.gains().iter().map(|g| g.name()).collect::<Vec<_>>().join(", ")
    }
    /// Whether the controller has gain `g`.
    pub fn has(self, g: Gain) -> bool {
        self.gains().contains(&g)
    }
    /// Degree of the closed-loop characteristic polynomial with the normalized plant (eqs. 11, 13, 14).
    pub fn order(self) -> usize {
        match self {
            Controller::Ip => 4,
            Controller::Mip | Controller::Mipd => 5,
        }
    }
    /// `g` with the gains this controller lacks set to 0.
    pub fn restrict(self, g: &Gains) -> Gains {
        let mut r = Gains::default();
        for &k in self.gains() {
            r.set(k, g.get(k));
        }
        r
    }
}

/// A name that is not the block kind of a [`Controller`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown controller kind '{name}'; known kinds: IP, MIP, MIPD")]
pub struct UnknownController {
    /// The name given.
    pub name: String,
}

impl std::str::FromStr for Controller {
    type Err = UnknownController;
    /// The controller of a block kind ([`Controller::kind`]), exactly as the registry spells it.
    fn from_str(name: &str) -> Result<Self, Self::Err> {
        Controller::ALL.into_iter().find(|c| c.kind() == name).ok_or_else(|| UnknownController { name: name.into() })
    }
}

impl fmt::Display for Controller {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Controller::Ip => "IP",
            Controller::Mip => "m-IP",
            Controller::Mipd => "m-IPD",
        })
    }
}

/// A controller gain (used to name gains in errors and in ratio assignment).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Gain {
    /// Proportional gain `K_p` (on the speed `ω`).
    Kp,
    /// Integral gain `K_i` (on the error `r − ω`).
    Ki,
    /// Derivative gain `K_d` (on the speed `ω`; m-IPD only).
    Kd,
    /// Time constant `T_d` of the output filter `1/(T_d s + 1)` (m-IP, m-IPD).
    Td,
}

impl Gain {
    /// The four gains, in the order `K_p, K_i, K_d, T_d`.
    pub const ALL: [Gain; 4] = [Gain::Kp, Gain::Ki, Gain::Kd, Gain::Td];
    /// Name as printed for the normalized gain, e.g. `K_p*`.
    pub fn name(self) -> &'static str {
        match self {
            Gain::Kp => "K_p*",
            Gain::Ki => "K_i*",
            Gain::Kd => "K_d*",
            Gain::Td => "T_d*",
        }
    }
}

impl fmt::Display for Gain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Controller gains `K_p, K_i, K_d, T_d` (0 where the controller has no such term). The same struct holds
/// normalized (starred) or physical gains; which one is meant is the caller's context.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Gains {
    /// `K_p`: dimensionless `K_p*`, or N.m.s/rad (000 eq. 7).
    pub kp: f64,
    /// `K_i`: dimensionless `K_i*`, or N.m/rad (000 eq. 8).
    pub ki: f64,
    /// `K_d`: dimensionless `K_d*`, or N.m.s2/rad (000 eq. 9).
    pub kd: f64,
    /// `T_d`: dimensionless `T_d*`, or s (000 eq. 10).
    pub td: f64,
}

impl Gains {
    /// The value of gain `g`.
    pub fn get(&self, g: Gain) -> f64 {
        match g {
            Gain::Kp => self.kp,
            Gain::Ki => self.ki,
            Gain::Kd => self.kd,
            Gain::Td => self.td,
        }
    }
    /// Set gain `g` to `v`.
    pub fn set(&mut self, g: Gain, v: f64) {
        match g {
            Gain::Kp => self.kp = v,
            Gain::Ki => self.ki = v,
            Gain::Kd => self.kd = v,
            Gain::Td => self.td = v,
        }
    }
}

impl fmt::Display for Gains {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "K_p = {}, K_i = {}, K_d = {}, T_d = {}", Num(self.kp), Num(self.ki), Num(self.kd), Num(self.td))
    }
}

/// The first violated condition of the Routh–Hurwitz criterion.
#[derive(Debug, Clone, PartialEq, thiserror::Error, Serialize, Deserialize)]
pub enum RouthViolation {
    /// A coefficient is not positive (necessary condition).
    #[error("coefficient a_{index} = {} is not positive (necessary condition)", Num(*value))]
    Coefficient {
        /// Power `i` of the coefficient `a_i` of `sⁱ`.
        index: usize,
        /// The coefficient, with the sign that makes the leading one positive.
        value: f64,
    },
    /// A first-column entry of the Routh table is not positive.
    #[error("Routh table row s^{power}: first-column entry {} is not positive ({sign_changes} sign changes: that many roots in the right half-plane, when no entry is zero)", Num(*value))]
    FirstColumn {
        /// The row `s^power` of the entry.
        power: usize,
        /// The entry.
        value: f64,
        /// Number of sign changes in the first column.
        sign_changes: usize,
    },
}

/// Why a real solution is not admissible.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Rejection {
    /// A gain (or `q + K_d*`) that must be positive is not.
    NonPositive {
        /// Name of the quantity, e.g. `K_i*` or `q + K_d*`.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The closed loop is not stable.
    Unstable(RouthViolation),
}

impl fmt::Display for Rejection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Rejection::NonPositive { name, value } => write!(f, "{name} = {} is not > 0", Num(*value)),
            Rejection::Unstable(v) => write!(f, "unstable: {v}"),
        }
    }
}

/// One real solution of a ratio assignment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    /// Normalized gains.
    pub gains: Gains,
    /// `τ = a_1/a_0 = K_p*/K_i*` (the time scale of the pole pattern).
    pub tau: f64,
    /// All characteristic ratios `γ_1..γ_{n−1}` of the closed loop.
    pub ratios: Vec<f64>,
    /// `None` when admissible.
    pub rejection: Option<Rejection>,
}

impl fmt::Display for Candidate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}, τ = {}: ", self.gains, Num(self.tau))?;
        match &self.rejection {
            None => write!(f, "admissible]"),
            Some(r) => write!(f, "{r}]"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_kind_names_parse_back_and_other_names_are_errors() {
        let names: Vec<&str> = Controller::ALL.iter().map(|c| c.kind()).collect();
        assert_eq!(names, ["IP", "MIP", "MIPD"]);
        for c in Controller::ALL {
            assert_eq!(c.kind().parse::<Controller>(), Ok(c));
        }
        // The paper's names (Display) and other spellings are not block kinds.
        for bad in ["m-IP", "ip", "Mip", "PI2DoF", ""] {
            let e = bad.parse::<Controller>().unwrap_err();
            assert_eq!(e, UnknownController { name: bad.to_string() });
            assert!(e.to_string().contains(&format!("'{bad}'")) && e.to_string().contains("IP, MIP, MIPD"), "{e}");
        }
        assert_eq!(Controller::Mip.to_string(), "m-IP");
    }
}
