//! The result table of a study, its CSV, the shard sidecar and [`merge`].
//!
//! CSV: header `run,<paths>,<alias.metric>...,error,ended`; one row per run in run order;
//! numbers in shortest round-trip form (`ryu`: `inf` for an infinite settling time), an
//! empty cell for a metric a failed run does not have, the error text (quoted when
//! needed) in `error`, and in `ended` which instance ended the run early and when (an FMU's
//! request; empty for a run to the end time: its metrics are over the run up to there). A sharded run also writes `<stem>.shard.json` next to the CSV:
//! `{ "format": "torsion-study-shard", "study": <fingerprint>, "shard": K, "shards": N,
//! "rows": <rows of the whole study>, "csv": "<stem>.csv" }`.

use super::errors::shown;
use super::{MergeProblem, Shard, StudyError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use torsion_core::output::{OutFile, Replace};

/// One run of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Run index (0-based, over the whole study).
    pub run: usize,
    /// The parameter values, in the order of the study's paths.
    pub params: Vec<f64>,
    /// The metric values in column order (empty when the run failed before it measured).
    pub metrics: Vec<f64>,
    /// Why the run failed.
    pub error: Option<String>,
    /// An instance ended the run before the end time: `<instance> at t = <time> s` (the
    /// metrics are over the run up to there).
    pub ended: Option<String>,
}

/// The rows of a study (or of one shard of it).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names after `run`: the paths, then `alias.metric`.
    pub columns: Vec<String>,
    /// How many of the columns are parameters.
    pub n_params: usize,
    /// The rows, in run order.
    pub rows: Vec<Row>,
    /// The study's fingerprint.
    pub fingerprint: String,
    /// The shard these rows are, if not the whole study.
    pub shard: Option<Shard>,
    /// Rows of the whole study.
    pub total: usize,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Sidecar {
    format: String,
    study: String,
    shard: usize,
    shards: usize,
    rows: usize,
    csv: String,
}

const SIDECAR: &str = "torsion-study-shard";
/// Largest shard sidecar [`merge`] reads (bytes).
const MAX_SIDECAR_BYTES: u64 = 1 << 20;

fn m(why: MergeProblem) -> StudyError {
    StudyError::Merge { why }
}

fn read_err(file: &Path) -> impl Fn(std::io::Error) -> StudyError + '_ {
    move |e| m(MergeProblem::Read { file: file.to_path_buf(), why: e.to_string() })
}

fn csv_err(file: &Path) -> impl Fn(csv::Error) -> StudyError + '_ {
    move |e| m(MergeProblem::Csv { file: file.to_path_buf(), why: e.to_string() })
}

impl Table {
    /// Value of column `name` of row `r` (`run`, a path or `alias.metric`; NaN when missing).
    pub fn value(&self, r: &Row, col: usize) -> f64 {
        if col < self.n_params {
            r.params[col]
        } else {
            r.metrics.get(col - self.n_params).copied().unwrap_or(f64::NAN)
        }
    }

    /// Index of column `name` among [`Table::columns`].
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// Column `name` (`run`, a path or `alias.metric`), one value per row (NaN for a
    /// metric of a failed run); `None` when there is no such column.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        if name == "run" {
            return Some(self.rows.iter().map(|r| r.run as f64).collect());
        }
        let c = self.column_index(name)?;
        Some(self.rows.iter().map(|r| self.value(r, c)).collect())
    }

    /// The rows for which `keep` is true (same columns, fingerprint, shard).
    pub fn filtered(&self, keep: impl FnMut(&Row) -> bool) -> Table {
        let mut keep = keep;
        Table { rows: self.rows.iter().filter(|r| keep(r)).cloned().collect(), ..self.clone_empty() }
    }

    fn clone_empty(&self) -> Table {
        Table {
            columns: self.columns.clone(),
            n_params: self.n_params,
            rows: vec![],
            fingerprint: self.fingerprint.clone(),
            shard: self.shard,
            total: self.total,
        }
    }

    /// Rows that failed.
    pub fn failed(&self) -> usize {
        self.rows.iter().filter(|r| r.error.is_some()).count()
    }

    /// The CSV text (module doc).
    pub fn to_csv(&self) -> Result<Vec<u8>, StudyError> {
        let mut w = csv::Writer::from_writer(Vec::new());
        let e = |x: csv::Error| StudyError::TableText { why: x.to_string() };
        let mut head = vec!["run".to_string()];
        head.extend(self.columns.iter().cloned());
        head.push("error".into());
        head.push("ended".into());
        w.write_record(&head).map_err(e)?;
        let mut b = ryu::Buffer::new();
        for r in &self.rows {
            let mut rec: Vec<String> = Vec::with_capacity(head.len());
            rec.push(r.run.to_string());
            for c in 0..self.columns.len() {
                let v = self.value(r, c);
                rec.push(if v.is_nan() { String::new() } else { b.format(v).to_string() });
            }
            rec.push(r.error.clone().unwrap_or_default());
            rec.push(r.ended.clone().unwrap_or_default());
            w.write_record(&rec).map_err(e)?;
        }
        w.into_inner().map_err(|x| StudyError::TableText { why: x.to_string() })
    }

    /// Write the CSV to `path`; a shard also writes its sidecar ([`Table::sidecar_path`],
    /// `<stem>.shard.json`, the file [`merge`] looks for). Nothing else is touched: a stale
    /// sidecar of an earlier sharded run is left to the runner's manifest.
    pub fn write_csv(&self, path: &Path) -> Result<(), StudyError> {
        self.write_csv_text(path, &self.to_csv()?)
    }

    /// [`Table::write_csv`] with the table's CSV text `csv` ([`Table::to_csv`]) made already
    /// (e.g. to charge its size to an output budget before anything is written).
    pub fn write_csv_text(&self, path: &Path, csv: &[u8]) -> Result<(), StudyError> {
        use torsion_core::output::{write_bytes, Replace};
        let out = |file: &Path| {
            let file = file.to_path_buf();
            move |e: torsion_core::output::OutputError| StudyError::Write { file, why: e.to_string() }
        };
        write_bytes(path, Replace::Listed, csv).map_err(out(path))?;
        if let Some(s) = self.shard {
            let side = sidecar_path(path);
            let csv = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let sc = Sidecar {
                format: SIDECAR.into(),
                study: self.fingerprint.clone(),
                shard: s.index,
                shards: s.count,
                rows: self.total,
                csv,
            };
            let text = serde_json::to_string_pretty(&sc).expect("a sidecar serializes") + "\n";
            write_bytes(&side, Replace::Listed, text.as_bytes()).map_err(out(&side))?;
        }
        Ok(())
    }

    /// The sidecar [`Table::write_csv`] writes next to `csv` for a shard's table
    /// (`None` for an unsharded table).
    pub fn sidecar_path(&self, csv: &Path) -> Option<PathBuf> {
        self.shard.map(|_| sidecar_path(csv))
    }

    /// Quantile `p ∈ [0, 1]` of column `name` over the rows where it is a number
    /// (linear interpolation between order statistics, numpy's default); `None` when no row has one.
    pub fn quantile(&self, name: &str, p: f64) -> Option<f64> {
        let mut v: Vec<f64> = self.column(name)?.into_iter().filter(|x| !x.is_nan()).collect();
        if v.is_empty() || !(0.0..=1.0).contains(&p) {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let h = p * (v.len() - 1) as f64;
        let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
        Some(v[lo] + (h - lo as f64) * (v[hi] - v[lo]))
    }
}

fn sidecar_path(csv: &Path) -> PathBuf {
    let stem = csv.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    csv.with_file_name(format!("{stem}.shard.json"))
}

/// What [`merge`] wrote: per table, the CSV path, the rows and the shards.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeReport {
    /// `(csv, rows, shards)`: the merged CSV written under `out`, its number of rows and
    /// the number of shards merged into it, in path order.
    pub tables: Vec<(PathBuf, usize, usize)>,
}

fn walk(dir: &Path, rel: &Path, out: &mut Vec<PathBuf>) -> Result<(), StudyError> {
    let here = dir.join(rel);
    let mut entries: Vec<PathBuf> =
        std::fs::read_dir(&here).map_err(read_err(&here))?.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if p.is_dir() {
            walk(dir, &rel.join(&name), out)?;
        } else if name.ends_with(".shard.json") {
            out.push(rel.join(name));
        }
    }
    Ok(())
}

/// Merge the shard outputs in `dirs` (each the output folder of one `--shard K/N` run)
/// into `out`: for every `*.shard.json` (same relative path in the shard folders), the
/// rows of all `N` shards in run order — exactly the CSV the unsharded run writes.
/// Errors: shards of different studies (fingerprints), different shard counts, a missing
/// or repeated shard, a CSV whose header or rows do not fit its sidecar.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<MergeReport, StudyError> {
    if dirs.is_empty() {
        return Err(m(MergeProblem::NoFolder));
    }
    let mut rels: Vec<PathBuf> = Vec::new();
    let out_c = out.canonicalize().ok();
    for d in dirs {
        if !d.is_dir() {
            return Err(m(MergeProblem::NotAFolder { dir: d.clone() }));
        }
        if let (Some(o), Ok(c)) = (&out_c, d.canonicalize()) {
            if c.starts_with(o) || o.starts_with(&c) {
                let relation = if c == *o {
                    "is"
                } else if c.starts_with(o) {
                    "contains"
                } else {
                    "is inside"
                };
                return Err(m(MergeProblem::OutOverlaps { out: out.to_path_buf(), dir: d.clone(), relation }));
            }
        }
        let mut found = Vec::new();
        walk(d, Path::new(""), &mut found)?;
        for f in found {
            if !rels.contains(&f) {
                rels.push(f);
            }
        }
    }
    if rels.is_empty() {
        return Err(m(MergeProblem::NoSidecar { dirs: dirs.to_vec() }));
    }
    rels.sort();
    let mut report = MergeReport { tables: vec![] };
    for rel in rels {
        let mut parts: Vec<(PathBuf, Sidecar)> = Vec::new();
        for d in dirs {
            let p = d.join(&rel);
            if !p.exists() {
                continue;
            }
            let text = torsion_core::output::read_text_bounded(&p, MAX_SIDECAR_BYTES).map_err(read_err(&p))?;
            let sc: Sidecar = serde_json::from_str(&text)
                .map_err(|e| m(MergeProblem::NotSidecar { file: p.clone(), why: e.to_string() }))?;
            if sc.format != SIDECAR {
                return Err(m(MergeProblem::Format { file: p, found: shown(&sc.format), expected: SIDECAR }));
            }
            parts.push((p, sc));
        }
        let (p0, s0) = &parts[0];
        for (p, s) in &parts[1..] {
            if s.study != s0.study {
                return Err(m(MergeProblem::DifferentStudies {
                    first: p0.clone(),
                    other: p.clone(),
                    first_study: shown(&s0.study),
                    other_study: shown(&s.study),
                }));
            }
            for (field, a, b) in [
                ("shards", s0.shards.to_string(), s.shards.to_string()),
                ("rows", s0.rows.to_string(), s.rows.to_string()),
                ("csv", s0.csv.clone(), s.csv.clone()),
            ] {
                if a != b {
                    return Err(m(MergeProblem::FieldDiffers {
                        first: p0.clone(),
                        other: p.clone(),
                        field,
                        first_value: shown(&a),
                        other_value: shown(&b),
                    }));
                }
            }
        }
        let n = s0.shards;
        let mut seen = vec![false; n];
        for (p, s) in &parts {
            if s.shard >= n {
                return Err(m(MergeProblem::ShardOutOfRange { file: p.clone(), shard: s.shard, count: n }));
            }
            if seen[s.shard] {
                return Err(m(MergeProblem::ShardTwice { file: p.clone(), shard: s.shard, count: n }));
            }
            seen[s.shard] = true;
        }
        let missing: Vec<usize> = (0..n).filter(|&k| !seen[k]).collect();
        if !missing.is_empty() {
            return Err(m(MergeProblem::Missing { table: rel, missing, count: n }));
        }
        let mut header: Option<csv::StringRecord> = None;
        let mut records: Vec<(usize, csv::StringRecord)> = Vec::with_capacity(s0.rows);
        for (p, s) in &parts {
            if s.csv.contains(['/', '\\']) || s.csv.starts_with('.') || !s.csv.ends_with(".csv") {
                return Err(m(MergeProblem::CsvName { file: p.clone() }));
            }
            let csv_path = p.with_file_name(&s.csv);
            torsion_core::output::check_regular(&csv_path)
                .map_err(|e| m(MergeProblem::Csv { file: csv_path.clone(), why: e.to_string() }))?;
            let mut r = csv::Reader::from_path(&csv_path).map_err(csv_err(&csv_path))?;
            let h = r.headers().map_err(csv_err(&csv_path))?.clone();
            match &header {
                None => header = Some(h),
                Some(h0) if *h0 != h => return Err(m(MergeProblem::HeaderDiffers { file: csv_path })),
                _ => {}
            }
            for rec in r.records() {
                let rec = rec.map_err(csv_err(&csv_path))?;
                let run: usize = rec
                    .get(0)
                    .and_then(|x| x.parse().ok())
                    .ok_or_else(|| m(MergeProblem::NoRunIndex { file: csv_path.clone() }))?;
                if run % n != s.shard {
                    return Err(m(MergeProblem::WrongShard { file: csv_path, run, shard: s.shard, count: n }));
                }
                records.push((run, rec));
            }
        }
        records.sort_by_key(|(i, _)| *i);
        if let Some(w) = records.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(m(MergeProblem::RunTwice { table: rel, run: w[0].0 }));
        }
        if records.len() != s0.rows || records.iter().enumerate().any(|(k, (i, _))| k != *i) {
            return Err(m(MergeProblem::RowCount { table: rel, found: records.len(), rows: s0.rows }));
        }
        let target_dir = out.join(rel.parent().unwrap_or(Path::new("")));
        let target = target_dir.join(&s0.csv);
        let werr = |why: String| m(MergeProblem::Write { file: target.clone(), why });
        let oerr = |e: torsion_core::output::OutputError| werr(e.to_string());
        let f = OutFile::create(&target, Replace::Listed).map_err(oerr)?;
        let mut w = csv::Writer::from_writer(f);
        w.write_record(header.as_ref().expect("a shard CSV has a header")).map_err(|e| werr(e.to_string()))?;
        for (_, rec) in &records {
            w.write_record(rec).map_err(|e| werr(e.to_string()))?;
        }
        let f = w.into_inner().map_err(|e| werr(e.error().to_string()))?;
        f.commit().map_err(oerr)?;
        torsion_core::output::add_to_manifest(&target_dir, std::slice::from_ref(&s0.csv)).map_err(oerr)?;
        report.tables.push((target, s0.rows, n));
    }
    Ok(report)
}
