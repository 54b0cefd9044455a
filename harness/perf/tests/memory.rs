//! Memory of a run with the StreamRecorder is flat in the number of steps; the in-memory
//! Recorder grows by its columns per step. Counted with `torsion_perf::alloc::Counting`.

use torsion_experiments::workloads::paper_ip;
use torsion_perf::{alloc, experiment};

#[global_allocator]
static A: alloc::Counting = alloc::Counting;

/// Peak heap bytes above the level before building (description made), for a run of `steps`.
fn peak_of(steps: u64, stream: bool) -> usize {
    let d = paper_ip().unwrap().desc().unwrap();
    let before = alloc::live();
    alloc::reset_peak();
    let mut b = d.builder().unwrap();
    if stream {
        b.observe(experiment::stream_recorder(&d, std::io::sink()));
    } else {
        b.observe(d.recorder(0));
    }
    let mut sys = b.build(d.base_step, d.start_time).unwrap();
    sys.run_steps(steps).unwrap();
    sys.terminate().unwrap();
    drop(sys);
    alloc::peak() - before
}

#[test]
fn stream_recorder_memory_is_flat_in_the_number_of_steps() {
    // One test function (the counters are process-wide; tests in one binary run in parallel).
    let _ = peak_of(100, true); // warm lazily initialized statics (block specs, registry)
    let s1 = peak_of(2_000, true);
    let s2 = peak_of(20_000, true);
    assert_eq!(s1, s2, "StreamRecorder peak heap: {s1} B at 2000 steps, {s2} B at 20 000 steps");
    let r1 = peak_of(2_000, false);
    let r2 = peak_of(20_000, false);
    eprintln!(
        "peak heap above baseline: StreamRecorder {s1} B (2000 steps), {s2} B (20 000 steps); Recorder {r1} B, {r2} B"
    );
    // Recorder: time + step + 6 columns = 8 × 8 B per row, Vec doubling: at least 18 000 rows more.
    assert!(r2 - r1 >= 18_000 * 64, "Recorder peak heap: {r1} B at 2000 steps, {r2} B at 20 000 steps");
}
