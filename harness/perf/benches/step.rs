//! Criterion benchmarks of the step loop. Workloads: `torsion_experiments::workloads` (the
//! papers' experiments) and `torsion_perf::experiment` (the inertia chain).
//!
//! `cargo bench -p torsion-perf --bench step [-- FILTER]`; groups:
//! - `do_step/<kind>`: one `do_step` of every registered block kind (default parameters; sampled
//!   kinds at `h = Ts`, others at 1e-4 s), through the `dyn Block` of its instance;
//! - `ip_bench`: the master step loop of the IP bench experiment (1000 base steps on a running
//!   system) with recording off, in-memory `Recorder` and `StreamRecorder` to a sink; the whole
//!   4 s experiment (build + 4000 steps); the hand-fused loops for reference;
//! - `backlash`: the IP bench experiment in the split layout with a backlash gear on the 10 µs
//!   base step (1000 steps);
//! - `scaling_steps`: the IP experiment for 400, 4000, 40 000 steps (build excluded);
//! - `scaling_blocks`: 1000 steps of a chain of N inertias (2N − 1 blocks);
//! - `sweep`: the hard-wired 1000-run q sweep (IP and m-IP, q 0.1..0.9) on all cores;
//! - `study`: a `monte_carlo` row of the study machinery against a row of the hard-wired sweep.
#![allow(missing_docs)] // criterion_group!/criterion_main! generate undocumented public functions

use criterion::{black_box, criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use std::time::Duration;
use torsion_blocks::{kinds, Arg, Args};
use torsion_core::Instance;
use torsion_design::Controller;
use torsion_experiments::workloads::{self, backlash_bench, paper_ip, steps};
use torsion_master::study::Exec;
use torsion_perf::experiment::{self, inertia_chain};
use torsion_perf::{fused, sweep};

fn do_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("do_step");
    for info in kinds() {
        let mut args = Args::new();
        if info.structural.iter().any(|(n, _)| *n == "table") {
            args.insert("table".into(), Arg::Table(vec![(0.0, 0.0), (1.0, 1.0), (2.0, 0.5)]));
        }
        let Ok(block) = torsion_blocks::create(info.kind, &args) else { continue };
        let mut inst = Instance::new("b", block);
        if inst.initialize(0.0).is_err() {
            continue;
        }
        let h = inst.sample_time().unwrap_or(1e-4);
        let mut t = 0.0;
        g.bench_function(info.kind, |b| {
            b.iter(|| {
                let (blk, v) = inst.parts();
                blk.do_step(t, h, v).unwrap();
                t += h;
            })
        });
    }
    g.finish();
}

fn ip_bench(c: &mut Criterion) {
    let e = paper_ip().unwrap();
    let d = e.desc().unwrap();
    let n = steps(&e);
    let mut g = c.benchmark_group("ip_bench");
    g.throughput(Throughput::Elements(1000));
    let mut sys = d.build().unwrap();
    g.bench_function("master_1000_steps_recording_off", |b| b.iter(|| sys.run_steps(1000).unwrap()));
    let mut bld = d.builder().unwrap();
    bld.observe(d.recorder(0));
    let mut sys_rec = bld.build(d.base_step, d.start_time).unwrap();
    g.bench_function("master_1000_steps_recorder", |b| b.iter(|| sys_rec.run_steps(1000).unwrap()));
    let mut bld = d.builder().unwrap();
    bld.observe(experiment::stream_recorder(&d, std::io::sink()));
    let mut sys_stream = bld.build(d.base_step, d.start_time).unwrap();
    g.bench_function("master_1000_steps_stream_sink", |b| b.iter(|| sys_stream.run_steps(1000).unwrap()));
    g.throughput(Throughput::Elements(n));
    g.bench_function("whole_4s_master", |b| b.iter(|| fused::master(black_box(&e), n).unwrap()));
    g.bench_function("whole_4s_master_recorder", |b| {
        b.iter(|| {
            let d = black_box(&e).desc().unwrap();
            let mut bld = d.builder().unwrap();
            bld.observe(d.recorder(n as usize + 2));
            let mut s = bld.build(d.base_step, d.start_time).unwrap();
            s.run_steps(n).unwrap();
            s
        })
    });
    g.bench_function("whole_4s_fused_equations", |b| b.iter(|| fused::equations(black_box(&e), n).unwrap()));
    g.bench_function("whole_4s_fused_blocks", |b| b.iter(|| fused::blocks(black_box(&e), n).unwrap()));
    g.bench_function("build_only", |b| b.iter(|| black_box(&e).desc().unwrap().build().unwrap()));
    g.finish();
}

fn backlash(c: &mut Criterion) {
    let mut g = c.benchmark_group("backlash");
    g.throughput(Throughput::Elements(1000));
    let mut sys = backlash_bench(0.02).unwrap().desc().unwrap().build().unwrap();
    g.bench_function("split_layout_1000_steps_h10us", |b| b.iter(|| sys.run_steps(1000).unwrap()));
    g.finish();
}

fn scaling_steps(c: &mut Criterion) {
    let d = paper_ip().unwrap().desc().unwrap();
    let mut g = c.benchmark_group("scaling_steps");
    for n in [400u64, 4000, 40_000] {
        g.throughput(Throughput::Elements(n));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            b.iter_batched_ref(|| d.build().unwrap(), |s| s.run_steps(n).unwrap(), BatchSize::LargeInput)
        });
    }
    g.finish();
}

fn scaling_blocks(c: &mut Criterion) {
    let mut g = c.benchmark_group("scaling_blocks");
    for n in [1usize, 4, 16, 64] {
        let mut sys = inertia_chain(n).unwrap().build(1e-4, 0.0).unwrap();
        g.throughput(Throughput::Elements(1000));
        g.bench_with_input(BenchmarkId::new("chain_1000_steps", n), &n, |b, _| b.iter(|| sys.run_steps(1000).unwrap()));
    }
    g.finish();
}

fn sweep_1000(c: &mut Criterion) {
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    let cfg = sweep::Config::default();
    g.bench_function("q_sweep_1000_runs", |b| b.iter(|| sweep::run(black_box(&cfg), None).unwrap()));
    g.finish();
}

/// Per-run cost of a `monte_carlo` row (study machinery, `Experiment::desc`, streamed
/// `step_info` metrics) against a row of the hard-wired q sweep (`torsion_perf::sweep::run_one`:
/// the same description, a builder and one online metrics observer), and 200 rows on 1 and 2
/// threads.
fn study(c: &mut Criterion) {
    let mut g = c.benchmark_group("study");
    g.sample_size(10).measurement_time(Duration::from_secs(6));
    g.bench_function("hardwired_sweep_row", |b| {
        b.iter(|| sweep::run_one(black_box(Controller::Ip), 0.2751, 4.0).unwrap())
    });
    let st = workloads::monte_carlo_study(200).unwrap();
    let mut i = 0;
    g.bench_function("monte_carlo_row", |b| {
        b.iter(|| {
            i = (i + 1) % 200;
            st.run_row(black_box(i))
        })
    });
    for t in [1usize, 2] {
        let ex = Exec { threads: Some(t), shard: None };
        g.bench_with_input(BenchmarkId::new("monte_carlo_200_rows_threads", t), &ex, |b, ex| {
            b.iter(|| st.run(ex, &|| {}).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, do_step, ip_bench, backlash, scaling_steps, scaling_blocks, sweep_1000, study);
criterion_main!(benches);
