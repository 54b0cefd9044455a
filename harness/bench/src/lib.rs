//! # torsion-bench — benchmark workloads shared by the criterion benches and the comparison
//!
//! (being built under issue 6; see `docs/performance.md`)
