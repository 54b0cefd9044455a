//! Recorder columns, aliases, decimation, CSV; streaming recorder.

use super::*;

fn sys_with(rec: Recorder) -> (System, Handle<Recorder>) {
    let mut b = builder(vec![ramp("src", 1.0, 0.0), gain("g", 2.0)], &[("src.y", "g.u")]);
    let h = b.observe(rec);
    (b.build(0.125, 0.0).unwrap(), h)
}

fn spec() -> Recorder {
    Recorder::new().every(3).record("src.y", "r").record("g.y", "y")
}

#[test]
fn columns_aliases_decimation_with_first_and_last_point() {
    let (mut sys, rec) = sys_with(spec());
    sys.run_steps(10).unwrap();
    let r = sys.observer(rec).unwrap();
    assert_eq!(r.aliases().collect::<Vec<_>>(), ["r", "y"]);
    assert_eq!(r.steps(), [0, 3, 6, 9, 10]);
    let t: Vec<f64> = r.steps().iter().map(|&k| k as f64 * 0.125).collect();
    assert_eq!(r.time(), t.as_slice());
    assert_eq!(r.series("r").unwrap(), t.as_slice());
    assert_eq!(r.series("y").unwrap(), t.iter().map(|x| 2.0 * x).collect::<Vec<_>>().as_slice());
    assert!(r.series("nope").is_none());
}

#[test]
fn segmented_runs_keep_the_decimation_grid() {
    let (mut sys, rec) = sys_with(spec());
    sys.run_steps(4).unwrap();
    assert_eq!(sys.observer(rec).unwrap().steps(), [0, 3, 4], "last point of the call included");
    sys.run_steps(3).unwrap();
    assert_eq!(sys.observer(rec).unwrap().steps(), [0, 3, 6, 7], "the provisional row at 4 was replaced");
    sys.run_until(1.25).unwrap();
    assert_eq!(sys.observer(rec).unwrap().steps(), [0, 3, 6, 9, 10]);
    sys.terminate().unwrap();
    assert_eq!(sys.observer(rec).unwrap().steps(), [0, 3, 6, 9, 10]);
}

#[test]
fn csv_has_header_and_rows_that_read_back_exactly() {
    let (mut sys, rec) = sys_with(spec());
    sys.run_steps(10).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.csv");
    let r = sys.observer(rec).unwrap();
    r.write_csv(&path).unwrap();
    let mut rd = csv::Reader::from_path(&path).unwrap();
    assert_eq!(rd.headers().unwrap(), vec!["time", "r", "y"]);
    let rows: Vec<Vec<f64>> =
        rd.records().map(|row| row.unwrap().iter().map(|x| x.parse::<f64>().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 5);
    for (j, row) in rows.iter().enumerate() {
        assert_eq!(row, &[r.time()[j], r.series("r").unwrap()[j], r.series("y").unwrap()[j]]);
    }
    // values that are not short decimals survive too
    let mut b = builder(vec![ramp("src", 1.0 / 3.0, 0.1)], &[]);
    let rec = b.observe(Recorder::new().record("src.y", "s"));
    let mut sys = b.build(0.1, 0.0).unwrap();
    sys.run_steps(7).unwrap();
    let mut buf = Vec::new();
    sys.observer(rec).unwrap().write_csv_to(&mut buf, "memory").unwrap();
    let mut rd = csv::Reader::from_reader(buf.as_slice());
    let s: Vec<f64> = rd.records().map(|row| row.unwrap()[1].parse().unwrap()).collect();
    assert_eq!(s, sys.observer(rec).unwrap().series("s").unwrap());
}

#[test]
fn streaming_recorder_writes_the_same_csv_as_it_goes() {
    let mut b = builder(vec![ramp("src", 1.0, 0.0), gain("g", 2.0)], &[("src.y", "g.u")]);
    let mem = b.observe(spec());
    let st = b.observe(StreamRecorder::new(Vec::<u8>::new()).every(3).record("src.y", "r").record("g.y", "y"));
    let mut sys = b.build(0.125, 0.0).unwrap();
    sys.run_steps(4).unwrap();
    sys.run_steps(6).unwrap();
    let bytes = sys.take_observer(st).unwrap().into_inner().unwrap();
    let mut want = Vec::new();
    sys.observer(mem).unwrap().write_csv_to(&mut want, "memory").unwrap();
    assert_eq!(String::from_utf8(bytes).unwrap(), String::from_utf8(want).unwrap());
}

#[test]
fn streaming_recorder_to_file_includes_last_point_at_terminate() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.csv");
    let mut b = builder(vec![ramp("src", 1.0, 0.0)], &[]);
    b.observe(StreamRecorder::to_file(&path).unwrap().every(4).record("src.y", "r"));
    let mut sys = b.build(0.5, 0.0).unwrap();
    sys.run_steps(6).unwrap();
    sys.terminate().unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text, "time,r\n0.0,0.0\n2.0,2.0\n3.0,3.0\n");
}

#[test]
fn recorder_specification_errors() {
    let bad = |r: Recorder| {
        let mut b = builder(vec![ramp("src", 1.0, 0.0)], &[]);
        b.observe(r);
        b.build(0.1, 0.0).err().expect("must fail")
    };
    let e = bad(Recorder::new().record("src.y", "a").record("src.y", "a"));
    assert!(matches!(&e, Error::Recorder { what } if what.contains("'a' is used twice")), "{e}");
    assert!(matches!(bad(Recorder::new().record("src.y", "time")), Error::Recorder { .. }));
    assert!(matches!(bad(Recorder::new().every(0).record("src.y", "a")), Error::Recorder { .. }));
    let e = bad(Recorder::new().record("src.w", "w"));
    assert!(matches!(&e, Error::UnknownVariable { known, .. } if known == "a, b, y"), "{e}");
    assert!(matches!(bad(Recorder::new().record("nope.y", "w")), Error::UnknownInstance { .. }));
}

#[test]
fn recorder_drops_rows_after_a_restored_step() {
    let (mut sys, rec) = sys_with(Recorder::new().record("g.y", "y"));
    sys.run_steps(5).unwrap();
    let snap = sys.snapshot().unwrap();
    sys.run_steps(5).unwrap();
    let straight = sys.observer(rec).unwrap().series("y").unwrap().to_vec();
    sys.restore(&snap).unwrap();
    sys.run_steps(5).unwrap();
    let r = sys.observer(rec).unwrap();
    assert_eq!(r.steps(), (0..=10).collect::<Vec<u64>>().as_slice());
    assert_eq!(r.series("y").unwrap(), straight.as_slice());
}
