//! A measured record: uniformly sampled torque command `u`, measured motor speed `y` and, for a
//! closed-loop experiment, the excitation `e` injected at the torque.
//!
//! # Sampling assumptions
//! Row `k` holds the values at `t_k = t_0 + k·Ts`: `u_k` is the torque command held (zero-order
//! hold) over `[t_k, t_{k+1})`, `y_k` the speed measured at `t_k` from the encoder's count
//! difference `(φ_k − φ_{k−1})/Ts`, which depends on `u` up to `u_{k−1}` — the layout of torsion's
//! recorder for a Gauss–Seidel run (a plant stepped after its encoder and controller).
//!
//! # Checks
//! Every value finite; time strictly increasing; every step within [`UNIFORM_TOLERANCE`]·Ts of the
//! mean step `Ts = (t_{n−1} − t_0)/(n − 1)` (printed CSV times carry round-off, a jitter of a
//! percent is a different sampling); at least [`MIN_SAMPLES`] and at most [`MAX_SAMPLES`] rows.

use crate::error::IdentifyError;
use std::path::Path;

/// Allowed deviation of one time step from the mean step, relative to the step.
pub const UNIFORM_TOLERANCE: f64 = 1e-3;
/// Fewest samples of a record.
pub const MIN_SAMPLES: usize = 256;
/// Most samples of a record (bounds memory: four series of `f64`, 320 MB).
pub const MAX_SAMPLES: usize = 10_000_000;

/// A checked, uniformly sampled record.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Sample time `Ts` (s): the mean step.
    pub ts: f64,
    /// First time `t_0` (s).
    pub t0: f64,
    /// Torque command `u_k` (N·m).
    pub u: Vec<f64>,
    /// Measured motor speed `y_k` (rad/s).
    pub y: Vec<f64>,
    /// Excitation `e_k` injected at the torque (N·m), for a closed-loop record.
    pub e: Option<Vec<f64>>,
}

/// The column names of a CSV record.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns<'a> {
    /// Time column (s), `time` by default.
    pub time: &'a str,
    /// Torque command column.
    pub input: &'a str,
    /// Measured speed column.
    pub output: &'a str,
    /// Excitation column (closed loop).
    pub excitation: Option<&'a str>,
}

impl Record {
    /// Check and build a record from series in memory (errors name it `record` and the series
    /// `t`, `u`, `y`, `e`).
    pub fn new(t: &[f64], u: Vec<f64>, y: Vec<f64>, e: Option<Vec<f64>>) -> Result<Record, IdentifyError> {
        let mut series: Vec<(&str, &[f64])> = vec![("u", &u), ("y", &y)];
        if let Some(e) = &e {
            series.push(("e", e));
        }
        for (name, s) in series.iter().chain(std::iter::once(&("t", t))) {
            if s.len() != t.len() {
                return Err(IdentifyError::LengthMismatch {
                    column: name.to_string(),
                    len: s.len(),
                    expected: t.len(),
                });
            }
            if let Some(k) = s.iter().position(|x| !x.is_finite()) {
                return Err(IdentifyError::NotFinite {
                    origin: "record".into(),
                    column: name.to_string(),
                    row: k + 1,
                    value: s[k].to_string(),
                });
            }
        }
        let (ts, t0) = check_time(t, "record")?;
        Ok(Record { ts, t0, u, y, e })
    }

    /// Read the columns `cols` of the CSV file `path` (a header row, then one row per sample).
    pub fn read_csv(path: &Path, cols: &Columns<'_>) -> Result<Record, IdentifyError> {
        let file = path.display().to_string();
        let csv_err = |m: String| IdentifyError::Csv { file: file.clone(), message: m };
        let mut rd = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_path(path)
            .map_err(|e| csv_err(e.to_string()))?;
        let header: Vec<String> = rd.headers().map_err(|e| csv_err(e.to_string()))?.iter().map(String::from).collect();
        let find = |name: &str, role: &'static str| {
            header.iter().position(|h| h == name).ok_or_else(|| IdentifyError::NoColumn {
                file: file.clone(),
                column: name.to_string(),
                role,
                header: header.join(", "),
            })
        };
        let mut idx = vec![find(cols.time, "--time")?, find(cols.input, "--input")?, find(cols.output, "--output")?];
        let names = [cols.time, cols.input, cols.output, cols.excitation.unwrap_or("")];
        if let Some(e) = cols.excitation {
            idx.push(find(e, "--excitation")?);
        }
        let mut data: Vec<Vec<f64>> = vec![Vec::new(); idx.len()];
        for (row, rec) in rd.records().enumerate() {
            let rec = rec.map_err(|e| csv_err(e.to_string()))?;
            if row >= MAX_SAMPLES {
                return Err(csv_err(format!(
                    "more than {MAX_SAMPLES} rows; a record holds at most {MAX_SAMPLES} samples"
                )));
            }
            for (c, &i) in idx.iter().enumerate() {
                let text = rec.get(i).unwrap_or("");
                match text.parse::<f64>() {
                    Ok(x) if x.is_finite() => data[c].push(x),
                    _ => {
                        return Err(IdentifyError::NotFinite {
                            origin: file.clone(),
                            column: names[c].to_string(),
                            row: row + 1,
                            value: format!("'{text}'"),
                        })
                    }
                }
            }
        }
        let (ts, t0) = check_time(&data[0], &file)?;
        let e = (data.len() == 4).then(|| data.pop().unwrap_or_default());
        let y = data.pop().unwrap_or_default();
        let u = data.pop().unwrap_or_default();
        Ok(Record { ts, t0, u, y, e })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.u.len()
    }

    /// True when the record has no samples (never, for a checked record).
    pub fn is_empty(&self) -> bool {
        self.u.is_empty()
    }

    /// Duration `n·Ts` (s).
    pub fn duration(&self) -> f64 {
        self.len() as f64 * self.ts
    }
}

/// Check strictly increasing, uniform time with enough samples; return `(Ts, t_0)`.
fn check_time(t: &[f64], origin: &str) -> Result<(f64, f64), IdentifyError> {
    if t.len() < MIN_SAMPLES {
        return Err(IdentifyError::TooShort {
            what: format!("{} samples, at least {MIN_SAMPLES} are needed", t.len()),
        });
    }
    if t.len() > MAX_SAMPLES {
        return Err(IdentifyError::TooShort {
            what: format!("{} samples is more than the {MAX_SAMPLES} a record may hold", t.len()),
        });
    }
    for k in 1..t.len() {
        if t[k] <= t[k - 1] {
            return Err(IdentifyError::NotMonotonic { origin: origin.into(), row: k + 1, t: t[k], t_prev: t[k - 1] });
        }
    }
    let ts = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    for k in 1..t.len() {
        let step = t[k] - t[k - 1];
        if (step - ts).abs() > UNIFORM_TOLERANCE * ts {
            return Err(IdentifyError::NonUniform {
                origin: origin.into(),
                row: k + 1,
                step,
                ts,
                tolerance: UNIFORM_TOLERANCE,
            });
        }
    }
    Ok((ts, t[0]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(n: usize) -> Vec<f64> {
        (0..n).map(|k| k as f64 * 1e-3).collect()
    }

    #[test]
    fn uniform_record_is_accepted_with_its_mean_step() {
        let r = Record::new(&t(1000), vec![0.0; 1000], vec![1.0; 1000], None).unwrap();
        assert!((r.ts - 1e-3).abs() < 1e-15 && r.t0 == 0.0 && r.len() == 1000);
    }

    #[test]
    fn bad_records_name_row_and_values() {
        let mut tt = t(1000);
        tt[500] = tt[499];
        assert!(matches!(
            Record::new(&tt, vec![0.0; 1000], vec![0.0; 1000], None),
            Err(IdentifyError::NotMonotonic { row: 501, .. })
        ));
        let mut tt = t(1000);
        tt[300] += 2e-4;
        let e = Record::new(&tt, vec![0.0; 1000], vec![0.0; 1000], None).unwrap_err();
        assert!(matches!(e, IdentifyError::NonUniform { row: 301, .. }), "{e}");
        let mut y = vec![0.0; 1000];
        y[7] = f64::NAN;
        let e = Record::new(&t(1000), vec![0.0; 1000], y, None).unwrap_err();
        assert!(matches!(&e, IdentifyError::NotFinite { row: 8, column, .. } if column == "y"), "{e}");
        let e = Record::new(&t(100), vec![0.0; 100], vec![0.0; 100], None).unwrap_err();
        assert!(matches!(e, IdentifyError::TooShort { .. }), "{e}");
        let e = Record::new(&t(1000), vec![0.0; 999], vec![0.0; 1000], None).unwrap_err();
        assert!(matches!(e, IdentifyError::LengthMismatch { len: 999, expected: 1000, .. }), "{e}");
    }

    #[test]
    fn csv_columns_and_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.csv");
        let mut s = String::from("time,tau,w,e\n");
        for k in 0..400 {
            s += &format!("{},{},{},{}\n", k as f64 * 1e-3, k, 2 * k, -(k as i64));
        }
        std::fs::write(&p, &s).unwrap();
        let cols = Columns { time: "time", input: "tau", output: "w", excitation: Some("e") };
        let r = Record::read_csv(&p, &cols).unwrap();
        assert_eq!((r.u[3], r.y[3], r.e.as_ref().unwrap()[3]), (3.0, 6.0, -3.0));
        let e = Record::read_csv(&p, &Columns { output: "speed", ..cols.clone() }).unwrap_err();
        assert!(
            e.to_string().contains("no column 'speed' (for --output)") && e.to_string().contains("time, tau, w, e")
        );
        std::fs::write(&p, s.replace("\n0.005,5,", "\n0.005,x,")).unwrap();
        let e = Record::read_csv(&p, &cols).unwrap_err();
        assert!(matches!(&e, IdentifyError::NotFinite { row: 6, column, .. } if column == "tau"), "{e}");
    }
}
