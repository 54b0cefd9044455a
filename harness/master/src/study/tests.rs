use super::*;
use crate::metrics;
use std::path::PathBuf;

/// The IP bench at q = 0.2751 (bench (0, 5)) with the gains of 000 Fig. 13, as a description.
fn ip_desc() -> SystemDesc {
    let mut d = crate::tests::desc::ip_bench();
    d.set_param("ctrl.Kp", 0.0457).unwrap();
    d.set_param("ctrl.Ki", 0.566).unwrap();
    d
}

fn specs(list: &[(&str, &str)]) -> Vec<MetricSpec> {
    list.iter().map(|(a, m)| MetricSpec { alias: a.to_string(), metric: Metric::parse(a, m).unwrap() }).collect()
}

fn grid(paths: &[&str], values: &[&[f64]], zip: bool) -> Plan {
    Plan::Grid {
        paths: paths.iter().map(|s| s.to_string()).collect(),
        values: values.iter().map(|v| v.to_vec()).collect(),
        zip,
    }
}

fn mc(n: usize, seed: u64) -> Plan {
    Plan::MonteCarlo {
        paths: vec!["plant.Jl".into(), "ctrl.Kp".into()],
        dists: vec![
            Dist::Uniform { lo: 0.8 * 5.7613e-3, hi: 1.2 * 5.7613e-3 },
            Dist::Normal { mean: 0.0457, sd: 0.003 },
        ],
        n,
        seed,
    }
}

/// [`options`] with its window inside a 0.3 s run.
fn short() -> MetricOptions {
    MetricOptions { window: Some((0.1, 0.3)), ..options() }
}

fn options() -> MetricOptions {
    MetricOptions {
        step: metrics::StepOptions { y_final: Some(10.0), ..Default::default() },
        window: Some((0.5, 1.0)),
        limit: Some(3.84),
        tol: 0.01,
        ..Default::default()
    }
}

const METRIC_LIST: &[(&str, &str)] = &[
    ("w_l", "overshoot"),
    ("w_l", "settling_time"),
    ("w_l", "rise_time"),
    ("w_l", "peak_to_peak"),
    ("w_l", "std"),
    ("tau", "max_abs"),
    ("tau", "frac_at_limit"),
    ("w_l", "final"),
];

#[test]
fn the_metrics_equal_step_info_and_the_window_statistics_of_a_recorded_run_of_the_same_row() {
    let mut d = ip_desc();
    d.recording.every = 3; // the observer must decimate like the recorder
    let st = Study::new(d, 1.0, mc(6, 11), specs(METRIC_LIST), options()).unwrap();
    let t = st.run(&Exec::default(), &|| {}).unwrap();
    assert_eq!(t.rows.len(), 6);
    for row in &t.rows {
        assert!(row.error.is_none(), "{row:?}");
        let (_, desc) = st.row_desc(row.run).unwrap();
        let sim = desc.simulate(1.0, |_| {}).unwrap();
        let r = &sim.recorder;
        let (time, wl, tau) = (r.time(), r.series("w_l").unwrap(), r.series("tau").unwrap());
        let info = metrics::step_info(time, wl, &options().step).unwrap();
        let win = |y: &[f64]| -> Vec<f64> {
            time.iter().zip(y).filter(|(t, _)| **t >= 0.5 - 1e-9 && **t <= 1.0 + 1e-9).map(|(_, v)| *v).collect()
        };
        let m = &row.metrics;
        // step_info fields: the same function on the same samples, exactly
        assert_eq!((m[0], m[1], m[2]), (info.overshoot, info.settling_time, info.rise_time), "run {}", row.run);
        assert_eq!(m[3], metrics::peak_to_peak(&win(wl)).unwrap());
        let sd = metrics::std(&win(wl)).unwrap();
        assert!((m[4] - sd).abs() <= 1e-9 * sd.max(1e-12) + 1e-12, "std {} vs {sd}", m[4]);
        assert_eq!(m[5], win(tau).iter().fold(0.0f64, |a, v| a.max(v.abs())));
        assert_eq!(m[6], metrics::frac_at_limit(&win(tau), 3.84, 0.01).unwrap());
        assert_eq!(m[7], *wl.last().unwrap());
    }
    // the rows differ (the samples vary the plant and the gain), so the check above is not vacuous
    let os = t.column("w_l.overshoot").unwrap();
    assert!(os.iter().any(|&x| x != os[0]), "{os:?}");
}

fn csv_of(st: &Study, exec: Exec) -> Vec<u8> {
    st.run(&exec, &|| {}).unwrap().to_csv().unwrap()
}

#[test]
fn threads_and_merged_shards_give_byte_identical_tables() {
    let st = Study::new(ip_desc(), 0.3, mc(13, 5), specs(METRIC_LIST), short()).unwrap();
    let one = csv_of(&st, Exec { threads: Some(1), shard: None });
    assert_eq!(one, csv_of(&st, Exec::default()));
    assert_eq!(one, csv_of(&st, Exec { threads: Some(3), shard: None }));
    let tmp = tempfile::tempdir().unwrap();
    let mut dirs = vec![];
    for k in 0..4 {
        let dir = tmp.path().join(format!("shard{k}")).join("script");
        std::fs::create_dir_all(&dir).unwrap();
        let t = st.run(&Exec { threads: Some(2), shard: Some(Shard::new(k, 4, "test").unwrap()) }, &|| {}).unwrap();
        assert_eq!(t.rows.iter().map(|r| r.run % 4).collect::<Vec<_>>(), vec![k; t.rows.len()]);
        t.write_csv(&dir.join("mc.csv")).unwrap();
        dirs.push(tmp.path().join(format!("shard{k}")));
    }
    let out = tmp.path().join("merged");
    let rep = merge(&dirs, &out).unwrap();
    assert_eq!(rep.tables.len(), 1);
    assert_eq!(std::fs::read(out.join("script/mc.csv")).unwrap(), one);
    // a missing shard and shards of another study are refused
    let e = merge(&dirs[..3], &tmp.path().join("m2")).unwrap_err().to_string();
    assert!(e.contains("shard(s) 3 of 4 missing"), "{e}");
    let other = Study::new(ip_desc(), 0.3, mc(13, 6), specs(METRIC_LIST), short()).unwrap();
    let t = other.run(&Exec { threads: None, shard: Some(Shard::new(3, 4, "t").unwrap()) }, &|| {}).unwrap();
    let odir = tmp.path().join("other");
    std::fs::create_dir_all(odir.join("script")).unwrap();
    t.write_csv(&odir.join("script/mc.csv")).unwrap();
    let mixed = [dirs[0].clone(), dirs[1].clone(), dirs[2].clone(), odir];
    let e = merge(&mixed, &tmp.path().join("m3")).unwrap_err().to_string();
    assert!(e.contains("different studies"), "{e}");
}

#[test]
fn a_rows_sample_depends_only_on_the_seed_and_its_index() {
    let a = mc(40, 9);
    let b = mc(7, 9);
    for i in 0..7 {
        assert_eq!(a.row(i), b.row(i));
    }
    assert_ne!(a.row(0), mc(7, 10).row(0));
    assert_ne!(a.row(0), a.row(1));
}

#[test]
fn the_grid_is_full_factorial_last_path_fastest_or_zipped() {
    let g = grid(&["a.x", "b.y"], &[&[1.0, 2.0], &[10.0, 20.0, 30.0]], false);
    let rows: Vec<Vec<f64>> = (0..g.len()).map(|i| g.row(i)).collect();
    assert_eq!(rows[0], [1.0, 10.0]);
    assert_eq!(rows[2], [1.0, 30.0]);
    assert_eq!(rows[3], [2.0, 10.0]);
    assert_eq!(rows.len(), 6);
    let z = grid(&["a.x", "b.y"], &[&[1.0, 2.0], &[10.0, 20.0]], true);
    assert_eq!((z.len(), z.row(1)), (2, vec![2.0, 20.0]));
}

#[test]
fn a_failed_run_is_a_row_with_its_error_and_the_study_goes_on() {
    // Jl < 0 is out of the TwoMass range; Kp = 5 N.m.s/rad drives the loop into the limit
    let st = Study::new(
        ip_desc(),
        0.2,
        grid(&["plant.Jl"], &[&[5.7613e-3, -1.0, 4e-3]], false),
        specs(&[("w_l", "final"), ("w_l", "diverged")]),
        MetricOptions::default(),
    )
    .unwrap();
    let t = st.run(&Exec::default(), &|| {}).unwrap();
    assert!(t.rows[0].error.is_none() && t.rows[2].error.is_none());
    let e = t.rows[1].error.as_deref().unwrap();
    assert!(e.contains("Jl") && e.contains("-1"), "{e}");
    assert_eq!(t.failed(), 1);
    let csv = String::from_utf8(t.to_csv().unwrap()).unwrap();
    let line = csv.lines().nth(2).unwrap();
    assert!(line.starts_with("1,-1.0,,,"), "{line}");
}

#[test]
fn bad_studies_are_refused_with_the_option_and_the_rule() {
    let m = || specs(&[("w_l", "overshoot")]);
    let o = MetricOptions::default;
    let err = |plan: Plan| Study::new(ip_desc(), 0.2, plan, m(), o()).unwrap_err().to_string();
    let e = err(grid(&["plant.nope"], &[&[1.0]], false));
    assert!(e.contains("plant.nope") && e.contains("no variable named 'nope'"), "{e}");
    let e = err(grid(&["nobody.Jl"], &[&[1.0]], false));
    assert!(e.contains("nobody.Jl") && e.contains("no instance named 'nobody'"), "{e}");
    let e = err(grid(&["plant.Jl"], &[&[]], false));
    assert!(e.contains("plant.Jl") && e.contains("empty"), "{e}");
    let e = err(grid(&["plant.Jl"], &[&[f64::NAN]], false));
    assert!(e.contains("not finite"), "{e}");
    let e = err(grid(&["plant.Jl", "ctrl.Kp"], &[&[1.0, 2.0], &[1.0]], true));
    assert!(e.contains("zip"), "{e}");
    let e = err(mc(0, 1));
    assert!(e.contains("n = 0") && e.contains("[1, 1000000]"), "{e}");
    let e = err(mc(10_000_000, 1));
    assert!(e.contains("n = 10000000") && e.contains("1000000"), "{e}");
    assert!(Study::new(ip_desc(), 0.2, mc(900_000, 1), m(), o()).is_ok()); // 1.8e8 steps ...
    let e = Study::new(ip_desc(), 100.0, mc(900_000, 1), m(), o()).unwrap_err();
    assert!(e.to_string().contains("more than the limit 10000000000"), "{e}"); // ... 100 s is not
    let e = Study::new(ip_desc(), 0.2, mc(2, 1), specs(&[("nope", "overshoot")]), o()).unwrap_err().to_string();
    assert!(e.contains("'nope' is not a recorded alias") && e.contains("w_l"), "{e}");
    assert!(Metric::parse("w_l", "wobble").unwrap_err().to_string().contains("known: overshoot"));
    let e = Study::new(ip_desc(), 0.2, mc(2, 1), specs(&[("tau", "frac_at_limit")]), o()).unwrap_err();
    assert!(e.to_string().contains("needs the option 'limit'"), "{e}");
    let e = Study::new(ip_desc(), 0.0005, mc(2, 1), m(), o()).unwrap_err().to_string();
    assert!(e.contains("t_end"), "{e}");
    for (spec, want) in
        [("0/0", "count must be in [1, 100000]"), ("5/4", "index must be in [0, 3]"), ("4/4", "[0, 3]"), ("x", "K/N")]
    {
        let e = Shard::parse(spec).unwrap_err().to_string();
        assert!(e.contains(spec) && e.contains(want), "{spec}: {e}");
    }
    assert_eq!(Shard::parse("3/4").unwrap(), Shard { index: 3, count: 4 });
    let e = Exec { threads: Some(0), shard: None }.check().unwrap_err().to_string();
    assert!(e.contains("threads = 0") && e.contains("[1, 256]"), "{e}");
}

#[test]
fn a_window_outside_the_run_and_overflowing_draws_are_refused() {
    let m = || specs(&[("w_l", "mean")]);
    let e = Study::new(ip_desc(), 0.3, mc(2, 1), m(), options()).unwrap_err().to_string();
    assert!(e.contains("window [0.5, 1] s lies outside the run [0, 0.3] s"), "{e}");
    let e = Dist::new("uniform", -1e308, 1e308, "plant.Jl").unwrap_err().to_string();
    assert!(e.contains("plant.Jl") && e.contains("overflows to inf"), "{e}");
    assert!(Dist::new("normal", 1e308, 1e308, "x.y").unwrap_err().to_string().contains("overflow"));
    assert!(Dist::new("lognormal", 700.0, 10.0, "x.y").unwrap_err().to_string().contains("overflow"));
    assert!(Dist::new("uniform", -1e307, 1e307, "x.y").is_ok());
}

#[test]
fn merge_names_the_differing_field_the_duplicated_run_and_refuses_a_shard_folder_as_out() {
    let st = Study::new(ip_desc(), 0.3, mc(4, 5), specs(&[("w_l", "overshoot")]), short()).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let mut dirs = vec![];
    for k in 0..2 {
        let dir = tmp.path().join(format!("s{k}/script"));
        let t = st.run(&Exec { threads: Some(1), shard: Some(Shard::new(k, 2, "t").unwrap()) }, &|| {}).unwrap();
        t.write_csv(&dir.join("mc.csv")).unwrap();
        dirs.push(tmp.path().join(format!("s{k}")));
    }
    let e = merge(&dirs, &dirs[0]).unwrap_err().to_string();
    assert!(e.contains("is the shard folder"), "{e}");
    // shard 0's table holds run 0 twice
    let csv0 = dirs[0].join("script/mc.csv");
    let text = std::fs::read_to_string(&csv0).unwrap();
    let row0 = text.lines().nth(1).unwrap().to_string();
    std::fs::write(&csv0, format!("{text}{row0}\n")).unwrap();
    let e = merge(&dirs, &tmp.path().join("m")).unwrap_err().to_string();
    assert!(e.contains("run 0 is in the shards more than once"), "{e}");
    std::fs::write(&csv0, text).unwrap();
    // a sidecar naming another csv
    let side = dirs[1].join("script/mc.shard.json");
    let s = std::fs::read_to_string(&side).unwrap().replace("\"mc.csv\"", "\"other.csv\"");
    std::fs::write(&side, s).unwrap();
    let e = merge(&dirs, &tmp.path().join("m2")).unwrap_err().to_string();
    assert!(e.contains("differ in \"csv\""), "{e}");
}

#[test]
fn study_errors_carry_the_option_the_value_and_the_rule_as_fields() {
    let m = || specs(&[("w_l", "overshoot")]);
    let o = MetricOptions::default;
    let new = |t_end: f64, plan: Plan, metrics: Vec<MetricSpec>, opt: MetricOptions| {
        Study::new(ip_desc(), t_end, plan, metrics, opt).unwrap_err()
    };
    let jl = || "plant.Jl".to_string();
    let e = new(0.2, grid(&["plant.Jl"], &[&[]], false), m(), o());
    assert_eq!(e, StudyError::Grid { path: jl(), why: GridProblem::Empty });
    let e = new(0.2, grid(&["plant.Jl"], &[&[1.0, f64::INFINITY]], false), m(), o());
    assert_eq!(e, StudyError::Grid { path: jl(), why: GridProblem::NotFinite { value: f64::INFINITY } });
    let e = new(0.2, grid(&["plant.Jl", "ctrl.Kp"], &[&[1.0, 2.0], &[1.0]], true), m(), o());
    let why = GridProblem::ZipLength { len: 1, first: jl(), first_len: 2 };
    assert_eq!(e, StudyError::Grid { path: "ctrl.Kp".into(), why });
    assert_eq!(new(0.2, mc(0, 1), m(), o()), StudyError::Runs { n: 0, max: MAX_RUNS });
    assert_eq!(new(-1.0, mc(2, 1), m(), o()), StudyError::TEnd { t_end: -1.0 });
    assert!(matches!(new(0.0005, mc(2, 1), m(), o()), StudyError::TEndGrid { .. }));
    let e = new(100.0, mc(900_000, 1), m(), o());
    assert_eq!(e, StudyError::TooManySteps { rows: 900_000, steps: 100_000, limit: MAX_TOTAL_STEPS });
    assert_eq!(new(0.2, mc(2, 1), vec![], o()), StudyError::NoMetric);
    let e = new(0.2, mc(2, 1), specs(&[("nope", "overshoot")]), o());
    let recorded: Vec<String> = ip_desc().recording.vars.iter().map(|r| r.alias.clone()).collect();
    assert!(recorded.len() >= 2);
    let why = MetricProblem::NotRecorded { alias: "nope".into(), recorded };
    assert_eq!(e, StudyError::Metric { alias: "nope".into(), metric: "overshoot".into(), why });
    let e = new(0.2, mc(2, 1), specs(&[("tau", "frac_at_limit")]), o());
    let why = MetricProblem::NeedsLimit;
    assert_eq!(e, StudyError::Metric { alias: "tau".into(), metric: "frac_at_limit".into(), why });
    let e = Metric::parse("w_l", "wobble").unwrap_err();
    let why = MetricProblem::Unknown { known: METRICS.iter().map(|(n, _)| *n).collect() };
    assert_eq!(e, StudyError::Metric { alias: "w_l".into(), metric: "wobble".into(), why });
    let w = |window| MetricOptions { window: Some(window), ..o() };
    assert_eq!(new(0.2, mc(2, 1), m(), w((2.0, 1.0))), StudyError::Window { t0: 2.0, t1: 1.0 });
    let e = new(0.3, mc(2, 1), m(), w((0.5, 1.0)));
    assert_eq!(e, StudyError::WindowOutside { t0: 0.5, t1: 1.0, start: 0.0, end: 0.3 });
    let e = new(0.2, mc(2, 1), m(), MetricOptions { limit: Some(3.84), tol: 5.0, ..o() });
    assert_eq!(e, StudyError::Tol { tol: 5.0, limit: 3.84 });
    let e = Exec { threads: Some(300), shard: None }.check().unwrap_err();
    assert_eq!(e, StudyError::Threads { threads: 300, max: MAX_THREADS });
    let bad = Plan::MonteCarlo { paths: vec![jl()], dists: vec![], n: 2, seed: 1 };
    assert_eq!(new(0.2, bad, m(), o()), StudyError::DistCount { dists: 0, paths: 1 });
}

#[test]
fn distribution_errors_carry_their_parameters_and_clip_a_long_kind() {
    let d = |kind: &str, a: f64, b: f64| match Dist::new(kind, a, b, "x.y").unwrap_err() {
        StudyError::Dist { path, why } => {
            assert_eq!(path, "x.y");
            why
        }
        e => panic!("{e}"),
    };
    assert_eq!(d("uniform", 2.0, 1.0), DistProblem::UniformOrder { lo: 2.0, hi: 1.0 });
    assert_eq!(d("uniform", -1e308, 1e308), DistProblem::UniformWidth { lo: -1e308, hi: 1e308 });
    assert_eq!(d("normal", 1.0, -1.0), DistProblem::NegativeSpread { kind: "normal", name: "sd", a: 1.0, b: -1.0 });
    let e = d("lognormal", 1.0, -1.0);
    assert_eq!(e, DistProblem::NegativeSpread { kind: "lognormal", name: "sigma", a: 1.0, b: -1.0 });
    assert_eq!(e.to_string(), "lognormal [mu, sigma] = [1, -1]: needs sigma >= 0");
    assert!(matches!(d("normal", 1e308, 1e308), DistProblem::NormalOverflow { sigmas, .. } if sigmas == 9.0));
    assert!(matches!(d("lognormal", 700.0, 10.0), DistProblem::LogNormalOverflow { mu, .. } if mu == 700.0));
    let long = "w".repeat(1_000_000);
    let DistProblem::UnknownKind { kind } = d(&long, 0.0, 1.0) else { panic!() };
    assert!(kind.starts_with("www") && kind.chars().count() < 300, "{} characters", kind.chars().count());
    let DistProblem::NotFinite { kind, .. } = d(&long, f64::NAN, 1.0) else { panic!() };
    assert!(kind.chars().count() < 300);
}

#[test]
fn merge_errors_name_the_files_the_shards_and_the_runs_as_fields() {
    let st = Study::new(ip_desc(), 0.3, mc(4, 5), specs(&[("w_l", "overshoot")]), short()).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let mut dirs = vec![];
    for k in 0..2 {
        let dir = tmp.path().join(format!("s{k}/script"));
        let t = st.run(&Exec { threads: Some(1), shard: Some(Shard::new(k, 2, "t").unwrap()) }, &|| {}).unwrap();
        t.write_csv(&dir.join("mc.csv")).unwrap();
        dirs.push(tmp.path().join(format!("s{k}")));
    }
    let why = |r: Result<MergeReport, StudyError>| match r.unwrap_err() {
        StudyError::Merge { why } => why,
        e => panic!("{e}"),
    };
    assert_eq!(why(merge(&[], &tmp.path().join("m"))), MergeProblem::NoFolder);
    let e = why(merge(&dirs, &dirs[1]));
    assert_eq!(e, MergeProblem::OutOverlaps { out: dirs[1].clone(), dir: dirs[1].clone(), relation: "is" });
    let e = why(merge(&dirs[..1], &tmp.path().join("m")));
    assert_eq!(e, MergeProblem::Missing { table: PathBuf::from("script/mc.shard.json"), missing: vec![1], count: 2 });
    let e = why(merge(&[dirs[0].clone(), dirs[0].clone()], &tmp.path().join("m")));
    assert_eq!(e, MergeProblem::ShardTwice { file: dirs[0].join("script/mc.shard.json"), shard: 0, count: 2 });
    // shard 1's table holds run 0 (of shard 0)
    let csv1 = dirs[1].join("script/mc.csv");
    let text = std::fs::read_to_string(&csv1).unwrap();
    let row0 = std::fs::read_to_string(dirs[0].join("script/mc.csv")).unwrap().lines().nth(1).unwrap().to_string();
    std::fs::write(&csv1, format!("{text}{row0}\n")).unwrap();
    let e = why(merge(&dirs, &tmp.path().join("m")));
    assert_eq!(e, MergeProblem::WrongShard { file: csv1.clone(), run: 0, shard: 1, count: 2 });
    std::fs::write(&csv1, &text).unwrap();
    let side = dirs[1].join("script/mc.shard.json");
    let s = std::fs::read_to_string(&side).unwrap();
    std::fs::write(&side, s.replace("\"rows\": 4", "\"rows\": 5")).unwrap();
    let e = why(merge(&dirs, &tmp.path().join("m")));
    let first = dirs[0].join("script/mc.shard.json");
    let want = MergeProblem::FieldDiffers {
        first,
        other: side.clone(),
        field: "rows",
        first_value: "4".into(),
        other_value: "5".into(),
    };
    assert_eq!(e, want);
    std::fs::write(&side, s.replace("torsion-study-shard", "other")).unwrap();
    let e = why(merge(&dirs, &tmp.path().join("m")));
    assert_eq!(e, MergeProblem::Format { file: side, found: "other".into(), expected: "torsion-study-shard" });
}

#[test]
fn a_study_past_its_deadline_stops_its_rows_and_says_how_many_finished() {
    use std::time::{Duration, Instant};
    let m = || specs(&[("w_l", "final")]);
    let exec = Exec { threads: Some(1), shard: None };
    // a far deadline changes nothing: the same table as without one
    let st = Study::new(ip_desc(), 0.3, mc(3, 2), m(), MetricOptions::default()).unwrap();
    let far = Deadline { at: Instant::now() + Duration::from_secs(3600), limit: Duration::from_secs(3600) };
    assert_eq!(st.run_until(&exec, &|| {}, Some(far)).unwrap(), st.run(&exec, &|| {}).unwrap());
    // a deadline already passed: no row starts
    let gone = Deadline { at: Instant::now(), limit: Duration::from_secs(2) };
    let e = st.run_until(&exec, &|| {}, Some(gone)).unwrap_err();
    assert_eq!(e, StudyError::TimeLimit { limit_s: 2.0, done: 0, rows: 3 });
    // rows of 5e6 base steps (seconds each at any speed): the deadline passes inside the first,
    // which stops within 1024 steps, so none finished
    let long = Study::new(ip_desc(), 5000.0, mc(2, 2), m(), MetricOptions::default()).unwrap();
    let soon = Deadline { at: Instant::now() + Duration::from_millis(50), limit: Duration::from_millis(50) };
    let e = long.run_until(&exec, &|| {}, Some(soon)).unwrap_err();
    assert_eq!(e, StudyError::TimeLimit { limit_s: 0.05, done: 0, rows: 2 });
    assert!(e.to_string().contains("after 0 of 2 runs"), "{e}");
}
