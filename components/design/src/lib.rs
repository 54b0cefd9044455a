//! Design math of torsion.
