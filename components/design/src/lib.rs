//! # torsion-design — the design math of both papers
//!
//! - [`poly`]: real polynomials, roots, Routh–Hurwitz.
//! - [`tf`]: rational transfer functions.
pub mod poly;
pub mod tf;

pub use poly::{Poly, RouthViolation};
pub use tf::Tf;
