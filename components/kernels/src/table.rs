//! `Table`: piecewise-linear interpolation of points `(t_i, y_i)`, held constant outside.
//!
//! ```text
//! y(t) = y_1 (t ≤ t_1);  y_i + (y_{i+1} − y_i)(t − t_i)/(t_{i+1} − t_i) (t_i ≤ t ≤ t_{i+1});  y_n (t ≥ t_n)
//! ```
//!
//! The points are caller-owned slices (`t` strictly increasing, at least one point, same length).

/// Interpolated value at `time`.
#[inline]
pub fn value(t: &[f64], y: &[f64], time: f64) -> f64 {
    let n = t.len();
    if time <= t[0] {
        return y[0];
    }
    if time >= t[n - 1] {
        return y[n - 1];
    }
    let i = t.partition_point(|&ti| ti <= time); // 1 ≤ i ≤ n − 1, t_{i−1} ≤ time < t_i
    let (t0, t1, y0, y1) = (t[i - 1], t[i], y[i - 1], y[i]);
    y0 + (y1 - y0) * (time - t0) / (t1 - t0)
}
