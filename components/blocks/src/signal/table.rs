//! Time table source: piecewise-linear interpolation of points `(t_i, y_i)`.
//!
//! ```text
//! y(t) = y_1                                              t ≤ t_1
//!      = y_i + (y_{i+1} − y_i)·(t − t_i)/(t_{i+1} − t_i)   t_i ≤ t ≤ t_{i+1}
//!      = y_n                                              t ≥ t_n
//! ```
//!
//! Outside its range the table is **held constant** at its first / last value
//! (no extrapolation). One point gives a constant. Times are absolute
//! simulation times in s; `y` has the unit of whatever it drives. A jump needs
//! two points with close but distinct times (times must be strictly increasing).
//!
//! Structural arguments (exactly one of them):
//! - `table`: `Arg::Table(vec![(t, y), ..])`;
//! - `file`: `Arg::Text(path)` of a CSV file with two comma-separated columns
//!   `t, y`. Fields are trimmed; empty lines and lines starting with `#` are
//!   skipped; the first record may be a header (it is taken as one when its
//!   fields are not both numbers). Parsed with the `csv` crate.
//!
//! Validation (errors name the row: the 1-based point index for `table`, the
//! 1-based line of the file for `file`): at least one point; both values of
//! every point finite numbers; exactly two columns; `t` strictly increasing.
//!
//! Like the other sources (see [`crate::signal::sources`]) `initialize(t0)`,
//! `evaluate(t)` and `do_step(t, h)` write `y(t0)`, `y(t)`, `y(t + h)`; no
//! state, no parameters.

use crate::registry::{Arg, Args};
use std::path::Path;
use std::sync::LazyLock;
use thiserror::Error;
use torsion_core::{restore_into, Block, BlockError, BlockSpec, VarSpec};

/// Errors building a [`Table`]. `origin` is `points` or `file '<path>'`.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TableError {
    /// No points at all.
    #[error("table {origin} has no points; at least one (t, y) point is needed")]
    Empty {
        /// Where the points come from: `points` or `file '<path>'`.
        origin: String,
    },
    /// A `t` or `y` that is NaN or infinite.
    #[error("table {origin}, row {row}: {column} = {value} is not finite; allowed: finite real")]
    NonFinite {
        /// Where the points come from: `points` or `file '<path>'`.
        origin: String,
        /// 1-based point index (`points`) or file line (`file`).
        row: u64,
        /// `t` or `y`.
        column: &'static str,
        /// The value (NaN or ±inf).
        value: f64,
    },
    /// A time not greater than the previous one.
    #[error("table {origin}, row {row}: t = {t} is not greater than t = {prev} of the previous row; times must be strictly increasing")]
    NotIncreasing {
        /// Where the points come from: `points` or `file '<path>'`.
        origin: String,
        /// 1-based point index (`points`) or file line (`file`).
        row: u64,
        /// The time of this row (s).
        t: f64,
        /// The time of the previous row (s).
        prev: f64,
    },
    /// A CSV record without exactly two fields.
    #[error("table {origin}, row {row}: {count} columns; exactly two (t, y) are needed")]
    Columns {
        /// Where the points come from: `points` or `file '<path>'`.
        origin: String,
        /// 1-based point index (`points`) or file line (`file`).
        row: u64,
        /// Number of fields of the record.
        count: usize,
    },
    /// A CSV field that does not parse as a number (outside a header).
    #[error("table {origin}, row {row}: {column} = '{text}' is not a number")]
    NotANumber {
        /// Where the points come from: `points` or `file '<path>'`.
        origin: String,
        /// 1-based point index (`points`) or file line (`file`).
        row: u64,
        /// `t` or `y`.
        column: &'static str,
        /// The field as read.
        text: String,
    },
    /// The file cannot be opened or the CSV reader failed.
    #[error("table {origin}: {message}")]
    Read {
        /// Where the points come from: `points` or `file '<path>'`.
        origin: String,
        /// The I/O or CSV error.
        message: String,
    },
    /// Not exactly one of the structural arguments `table` and `file`, or one of the wrong type.
    #[error("Table needs exactly one structural argument, 'table' (points) or 'file' (CSV path): {what}")]
    Args {
        /// What is wrong with the arguments.
        what: String,
    },
}

impl From<TableError> for BlockError {
    fn from(e: TableError) -> Self {
        BlockError::Other(e.to_string())
    }
}

/// Piecewise-linear time table.
#[derive(Debug, Clone)]
pub struct Table {
    t: Vec<f64>,
    y: Vec<f64>,
}

impl Table {
    value_refs! {
        /// Output `y`: the interpolated value at the current time (unit of what it drives).
        Y = 0 => "y",
    }

    /// Table from points (validated; rows are the 1-based point indices).
    pub fn new(points: Vec<(f64, f64)>) -> Result<Table, TableError> {
        let rows: Vec<(u64, f64, f64)> = points.iter().enumerate().map(|(i, &(t, y))| (i as u64 + 1, t, y)).collect();
        Self::from_rows(&rows, "points")
    }

    /// Table from a CSV file (see the module documentation for the format).
    pub fn from_csv_path(path: impl AsRef<Path>) -> Result<Table, TableError> {
        let path = path.as_ref();
        let origin = format!("file '{}'", path.display());
        let text = torsion_core::output::read_bounded(path, torsion_core::output::MAX_READ_BYTES)
            .map_err(|e| TableError::Read { origin: origin.clone(), message: format!("cannot open: {e}") })?;
        Self::from_csv_reader(text.as_slice(), &origin)
    }

    /// Table from CSV text read from `rdr`; `origin` names the source in errors.
    pub fn from_csv_reader(rdr: impl std::io::Read, origin: &str) -> Result<Table, TableError> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(rdr);
        let mut rows = Vec::new();
        for (k, rec) in reader.records().enumerate() {
            let rec = rec.map_err(|e| TableError::Read { origin: origin.to_string(), message: e.to_string() })?;
            let row = rec.position().map_or(k as u64 + 1, |p| p.line());
            if rec.len() != 2 {
                return Err(TableError::Columns { origin: origin.to_string(), row, count: rec.len() });
            }
            let (a, b) = (rec[0].parse::<f64>(), rec[1].parse::<f64>());
            let bad = |column: &'static str, text: &str| TableError::NotANumber {
                origin: origin.to_string(),
                row,
                column,
                text: text.to_string(),
            };
            match (a, b) {
                (Ok(t), Ok(y)) => rows.push((row, t, y)),
                (Err(_), Err(_)) if k == 0 => {} // header
                (Err(_), _) => return Err(bad("t", &rec[0])),
                (_, Err(_)) => return Err(bad("y", &rec[1])),
            }
        }
        Self::from_rows(&rows, origin)
    }

    fn from_rows(rows: &[(u64, f64, f64)], origin: &str) -> Result<Table, TableError> {
        if rows.is_empty() {
            return Err(TableError::Empty { origin: origin.to_string() });
        }
        let mut tab = Table { t: Vec::with_capacity(rows.len()), y: Vec::with_capacity(rows.len()) };
        for &(row, t, y) in rows {
            for (column, value) in [("t", t), ("y", y)] {
                if !value.is_finite() {
                    return Err(TableError::NonFinite { origin: origin.to_string(), row, column, value });
                }
            }
            if let Some(&prev) = tab.t.last() {
                if t <= prev {
                    return Err(TableError::NotIncreasing { origin: origin.to_string(), row, t, prev });
                }
            }
            tab.t.push(t);
            tab.y.push(y);
        }
        Ok(tab)
    }

    /// Constructor for the registry: exactly one of `table` / `file`.
    pub fn from_args(args: &Args) -> Result<Box<dyn Block>, BlockError> {
        let tab = match (args.get("table"), args.get("file")) {
            (Some(Arg::Table(p)), None) => Table::new(p.clone())?,
            (None, Some(Arg::Text(path))) => Table::from_csv_path(path)?,
            (Some(_), Some(_)) => return Err(TableError::Args { what: "both were given".into() }.into()),
            (None, None) => return Err(TableError::Args { what: "neither was given".into() }.into()),
            (Some(other), None) => {
                return Err(TableError::Args { what: format!("'table' must be points, got {other:?}") }.into())
            }
            (None, Some(other)) => {
                return Err(TableError::Args { what: format!("'file' must be a path (text), got {other:?}") }.into())
            }
        };
        Ok(Box::new(tab))
    }

    /// The points `(t, y)`.
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.t.iter().copied().zip(self.y.iter().copied())
    }

    /// Interpolated value at `t`, held constant outside the range (kernel
    /// [`torsion_kernels::table::value`]).
    pub fn value(&self, t: f64) -> f64 {
        torsion_kernels::table::value(&self.t, &self.y, t)
    }
}

static SPEC: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Table",
        "piecewise-linear time table, held constant outside its range",
        vec![VarSpec::output("y", "").describe("interpolated table value")],
    )
});

impl Block for Table {
    fn spec(&self) -> &BlockSpec {
        &SPEC
    }
    fn configure(&mut self, _v: &[f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[Self::Y] = self.value(t0);
        Ok(())
    }
    fn evaluate(&mut self, t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[Self::Y] = self.value(t);
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[Self::Y] = self.value(t + h);
        Ok(())
    }
    fn state(&mut self, _out: &mut Vec<f64>) -> Result<(), BlockError> {
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        restore_into(&mut [], s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registry::{create, instantiate};
    use std::path::PathBuf;

    /// A CSV file in the temp dir with a unique name, removed on drop.
    struct TempCsv(PathBuf);
    impl TempCsv {
        fn new(tag: &str, text: &str) -> TempCsv {
            let p = std::env::temp_dir().join(format!("torsion_table_{}_{tag}.csv", std::process::id()));
            std::fs::write(&p, text).unwrap();
            TempCsv(p)
        }
    }
    impl Drop for TempCsv {
        fn drop(&mut self) {
            let _ = std::fs::remove_file(&self.0);
        }
    }

    fn args_points(p: Vec<(f64, f64)>) -> Args {
        let mut a = Args::new();
        a.insert("table".into(), Arg::Table(p));
        a
    }
    fn args_file(p: &Path) -> Args {
        let mut a = Args::new();
        a.insert("file".into(), Arg::Text(p.display().to_string()));
        a
    }

    #[test]
    fn table_interpolates_linearly_and_holds_outside() {
        let tab = Table::new(vec![(1.0, 0.0), (2.0, 10.0), (4.0, 6.0)]).unwrap();
        for (t, y) in
            [(-5.0, 0.0), (1.0, 0.0), (1.25, 2.5), (2.0, 10.0), (3.0, 8.0), (3.5, 7.0), (4.0, 6.0), (100.0, 6.0)]
        {
            assert!((tab.value(t) - y).abs() < 1e-12, "t = {t}: {} vs {y}", tab.value(t));
        }
        let one = Table::new(vec![(0.5, 7.0)]).unwrap();
        assert_eq!((one.value(-1.0), one.value(0.5), one.value(9.0)), (7.0, 7.0, 7.0));
        // through the registry and an instance: y(t) at the communication points
        let mut i = instantiate("tab", "Table", &args_points(vec![(0.0, 0.0), (1.0, 2.0)]), &[]).unwrap();
        i.initialize(0.0).unwrap();
        assert_eq!(i.get("y").unwrap(), 0.0);
        for _ in 0..3 {
            i.step(0.5).unwrap();
        }
        assert_eq!(i.get("y").unwrap(), 2.0, "held after the last point at t = 1.5");
    }

    #[test]
    fn table_loads_csv_with_header_comments_and_blank_lines() {
        let f = TempCsv::new("good", "t, y\n# a comment\n0, 1\n\n 0.5 ,2\n2,-1\n");
        let tab = Table::from_csv_path(&f.0).unwrap();
        assert_eq!(tab.points().collect::<Vec<_>>(), vec![(0.0, 1.0), (0.5, 2.0), (2.0, -1.0)]);
        let mut b = create("Table", &args_file(&f.0)).unwrap();
        let mut v = vec![0.0];
        b.configure(&v).unwrap();
        b.initialize(0.0, &mut v).unwrap();
        b.do_step(0.0, 1.25, &mut v).unwrap();
        assert!((v[0] - 0.5).abs() < 1e-12, "y(1.25) halfway from 2 to -1: {}", v[0]);
    }

    #[test]
    fn table_csv_with_bad_row_names_the_row() {
        let cases = [
            ("nan_text", "t,y\n0,0\n1,abc\n", "row 3: y = 'abc' is not a number"),
            ("nan_t", "0,0\nx,1\n", "row 2: t = 'x' is not a number"),
            ("comment", "# c\n\n0,0\n1,abc\n", "row 4: y = 'abc'"),
            ("cols", "0,0\n1,2,3\n", "row 2: 3 columns"),
            ("order", "0,0\n1,1\n1,2\n", "row 3: t = 1 is not greater than t = 1"),
            ("inf", "0,0\n1,inf\n", "row 2: y = inf is not finite"),
            ("empty", "t,y\n", "has no points"),
        ];
        for (tag, text, want) in cases {
            let f = TempCsv::new(tag, text);
            let e = Table::from_csv_path(&f.0).unwrap_err().to_string();
            assert!(e.contains(want) && e.contains(&f.0.display().to_string()), "{tag}: {e}");
        }
        let e = Table::from_csv_path("/nonexistent/torsion.csv").unwrap_err().to_string();
        assert!(e.contains("/nonexistent/torsion.csv") && e.contains("cannot open"), "{e}");
    }

    #[test]
    fn table_bad_points_and_arguments_are_errors() {
        let e = Table::new(vec![]).unwrap_err().to_string();
        assert!(e.contains("no points"), "{e}");
        let e = Table::new(vec![(0.0, 1.0), (-1.0, 2.0)]).unwrap_err().to_string();
        assert!(e.contains("row 2") && e.contains("strictly increasing"), "{e}");
        let e = Table::new(vec![(0.0, f64::NAN)]).unwrap_err().to_string();
        assert!(e.contains("row 1: y = NaN is not finite"), "{e}");
        let e = create("Table", &Args::new()).err().unwrap().to_string();
        assert!(e.contains("Table") && e.contains("neither"), "{e}");
        let mut a = args_points(vec![(0.0, 1.0)]);
        a.insert("file".into(), Arg::Text("x.csv".into()));
        assert!(create("Table", &a).err().unwrap().to_string().contains("both"));
        let mut a = Args::new();
        a.insert("table".into(), Arg::Num(1.0));
        assert!(create("Table", &a).err().unwrap().to_string().contains("must be points"));
        let mut a = Args::new();
        a.insert("points".into(), Arg::Num(1.0));
        assert!(create("Table", &a).err().unwrap().to_string().contains("unknown structural argument"));
    }
}
