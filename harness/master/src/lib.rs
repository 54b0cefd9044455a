//! Master of torsion.
