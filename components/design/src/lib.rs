//! # torsion-design — the design math of both papers
//!
//! - [`poly`]: real polynomials, roots, Routh–Hurwitz.
pub mod poly;

pub use poly::{Poly, RouthViolation};
