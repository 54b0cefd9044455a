//! `Saturation`: `y = min(max(u, lo), hi)`, `at_limit = +1` above `hi`, `−1` below `lo`, else 0.

/// Parameters (`lo ≤ hi`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Params {
    /// Lower limit.
    pub lo: f64,
    /// Upper limit.
    pub hi: f64,
}

/// `(y, at_limit)` for input `u`.
#[inline]
pub fn apply(p: &Params, u: f64) -> (f64, f64) {
    if u > p.hi {
        (p.hi, 1.0)
    } else if u < p.lo {
        (p.lo, -1.0)
    } else {
        (u, 0.0)
    }
}
