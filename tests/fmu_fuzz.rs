//! Fuzzing of the FMU importer (issue 14): random sequences of [`Instance`] calls on
//! torsion's own FMI 2.0 and FMI 3.0 FMUs opened with `torsion_fmu`, each applied to the
//! FMU-backed instance and to the native instance of the same kind with the same settings
//! (`torsion_blocks::create` + `Instance::new` + the baked values). The calls: set by name
//! (parameters, inputs, outputs, locals, unknown names) with NaN, ±inf, ±1e300, zero,
//! negative, bounds and values next to them; get; enter / exit initialization with a
//! random start time; steps with h = 0, negative, NaN, ±inf, tiny, huge and non-multiples
//! of the sample time, some at a communication point other than the current time;
//! snapshot, restore (own, and the other instance's snapshot); terminate; reset; all in
//! any phase. Asserted after every call:
//!
//! - no panic (an FMU crash would end the test binary);
//! - the native instance and the FMU instance both accept the call, or both refuse it
//!   with a non-empty message (narrowed where FMI differs: [`open_bound`], [`fmi_error`],
//!   a communication point other than the current time, integers beyond Int32);
//! - time agrees, and after a call both accept, the phase agrees and every value (and the
//!   value a `get` returned) is bit-identical (integers: equal, see [`same_value`]).
//!
//! `cargo test --test fmu_fuzz` runs a fixed set of 24 sequences per FMI version (seconds,
//! deterministic seed); `TORSION_FUZZ_CASES=N cargo test --test fmu_fuzz` runs N new ones.

use proptest::prelude::*;
use proptest::test_runner::{RngAlgorithm, TestRng, TestRunner};
use std::sync::{Arc, OnceLock};
use torsion_blocks::plant::BenchParams;
use torsion_core::{Error, Instance, Snapshot, VarSpec, VarType};
use torsion_fmi::{FmiVersion, Settings};
use torsion_fmu::{Fmu, OpenOptions};

#[path = "fmi_support/mod.rs"]
mod fmi_support;
use fmi_support::work;

fn cases() -> u32 {
    std::env::var("TORSION_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(24)
}

/// The kinds fuzzed, with the settings they are exported with: a continuous plant, a sampled
/// controller with tunable gains, a sampled sensor with an integer parameter, a nonlinear element,
/// sampled sources with integer parameters and a state (`Prbs`, `Noise`), a block with a text argument (`Sum`).
fn kinds() -> Vec<(&'static str, Settings)> {
    let b = BenchParams::new(0, 5, 4).unwrap();
    vec![
        ("TwoMass", Settings::new().set("Jm", b.jm).set("Jl", b.jl).set("Ks", b.ks).set("b", 1e-4)),
        ("IP", Settings::new().set("Ts", b.ts).set("Kp", 0.05).set("Ki", 2.0).set("u_min", -3.84).set("u_max", 3.84)),
        ("Encoder", Settings::new().set("Ts", b.ts).set("ppr", b.ppr as f64)),
        ("Backlash", Settings::new().set("alpha", 0.05).set("Km", 50.0).set("cm", 0.01)),
        ("Inertia", Settings::new().set("J", 2e-3).set("b", 1e-3)),
        ("Friction", Settings::new()),
        ("MIPD", Settings::new().set("Ts", b.ts)),
        ("PID2DoF", Settings::new().set("Ts", b.ts)),
        ("Saturation", Settings::new()),
        ("Quantizer", Settings::new()),
        ("Sine", Settings::new()),
        ("NMassChain", Settings::new().arg("n", torsion_blocks::Arg::Num(3.0))),
        ("Prbs", Settings::new().set("n", 7.0).set("bit_samples", 2.0).set("seed", 9.0)),
        ("Noise", Settings::new().set("sd", 0.5)),
        ("Sum", Settings::new().arg("signs", torsion_blocks::Arg::Text("+-+".into()))),
    ]
}

/// One exported kind: its settings and the opened FMU.
struct Kind {
    kind: &'static str,
    settings: Settings,
    fmu: Arc<Fmu>,
}

fn exported(v: FmiVersion) -> &'static [Kind] {
    static K2: OnceLock<Vec<Kind>> = OnceLock::new();
    static K3: OnceLock<Vec<Kind>> = OnceLock::new();
    let cell = if v == FmiVersion::Fmi2 { &K2 } else { &K3 };
    cell.get_or_init(|| {
        // The FMUs live in statics, which are never dropped, so their unpacked folders would
        // outlive the process: unpack them under the test's work folder, emptied per run.
        let unpacked = work().join(format!("fmu_fuzz_unpacked_{v:?}"));
        let _ = std::fs::remove_dir_all(&unpacked);
        std::fs::create_dir_all(&unpacked).unwrap();
        let opts = OpenOptions { temp_root: Some(unpacked) };
        kinds()
            .into_iter()
            // FMI 3 exports NMassChain's indexed rows as arrays, which the importer does not
            // read (docs/fmi.md, "Import": not in the table).
            .filter(|(kind, _)| !(v == FmiVersion::Fmi3 && *kind == "NMassChain"))
            .map(|(kind, s)| {
                let s = s.fmi(v);
                let p = work().join(format!("{kind}_{v:?}.fmu"));
                fmi_support::export(kind, &s, &p);
                let fmu = Fmu::open_with(&p, &opts).unwrap_or_else(|e| panic!("{e}"));
                Kind { kind, settings: s, fmu }
            })
            .collect()
    })
}

/// The native instance: the block of `k.kind` with the baked values set.
fn native(k: &Kind) -> Instance {
    let block = torsion_blocks::create(k.kind, &k.settings.args).unwrap();
    let mut i = Instance::new("native", block);
    bake(k, &mut i);
    i
}

fn bake(k: &Kind, i: &mut Instance) {
    for (n, x) in &k.settings.values {
        i.set(n, *x).unwrap();
    }
}

/// An index into a list of any length, as a fraction `.0 / 2^64` of it.
#[derive(Debug, Clone, Copy)]
struct Ix(u64);

impl Ix {
    fn index(self, len: usize) -> usize {
        ((len as u128 * self.0 as u128) >> 64) as usize
    }
}

/// A value to set, resolved against the variable it goes to.
#[derive(Debug, Clone, Copy)]
enum Val {
    Nan,
    Inf,
    NegInf,
    Huge,
    NegHuge,
    Zero,
    NegZero,
    /// The start value times a factor in [-3, 3].
    Scaled(f64),
    /// The lower or upper bound (or its neighbour one ulp inside or outside).
    Bound {
        upper: bool,
        nudge: i8,
    },
    /// A whole number (integers, booleans, counts).
    Whole(i32),
    Any(f64),
}

fn val() -> impl Strategy<Value = Val> {
    prop_oneof![
        1 => Just(Val::Nan),
        1 => Just(Val::Inf),
        1 => Just(Val::NegInf),
        1 => Just(Val::Huge),
        1 => Just(Val::NegHuge),
        1 => Just(Val::Zero),
        1 => Just(Val::NegZero),
        4 => (-3.0..3.0f64).prop_map(Val::Scaled),
        3 => (any::<bool>(), -1i8..=1).prop_map(|(upper, nudge)| Val::Bound { upper, nudge }),
        2 => (-3i32..10).prop_map(Val::Whole),
        2 => any::<f64>().prop_map(Val::Any),
    ]
}

fn resolve(v: Val, var: Option<&VarSpec>) -> f64 {
    let (start, lo, hi) = var.map_or((1.0, f64::NEG_INFINITY, f64::INFINITY), |v| (v.start, v.min, v.max));
    let ulp = |x: f64, up: bool| {
        if !x.is_finite() {
            x
        } else if up {
            x.next_up()
        } else {
            x.next_down()
        }
    };
    match v {
        Val::Nan => f64::NAN,
        Val::Inf => f64::INFINITY,
        Val::NegInf => f64::NEG_INFINITY,
        Val::Huge => 1e300,
        Val::NegHuge => -1e300,
        Val::Zero => 0.0,
        Val::NegZero => -0.0,
        Val::Scaled(f) => start * f,
        Val::Bound { upper, nudge } => {
            let b = if upper { hi } else { lo };
            match nudge {
                0 => b,
                n => ulp(b, n > 0),
            }
        }
        Val::Whole(n) => n as f64,
        Val::Any(x) => x,
    }
}

/// A communication step size relative to the nominal step `h0`.
#[derive(Debug, Clone, Copy)]
enum Step {
    Nominal(u8),
    Zero,
    Negative,
    Nan,
    Inf,
    Tiny,
    Huge,
    /// `h0` times a factor in (0, 3) (mostly not a multiple of a sample time).
    Odd(f64),
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        6 => (1u8..4).prop_map(Step::Nominal),
        1 => Just(Step::Zero),
        1 => Just(Step::Negative),
        1 => Just(Step::Nan),
        1 => Just(Step::Inf),
        1 => Just(Step::Tiny),
        1 => Just(Step::Huge),
        2 => (0.01..3.0f64).prop_map(Step::Odd),
    ]
}

fn resolve_step(s: Step, h0: f64) -> f64 {
    match s {
        Step::Nominal(n) => h0 * n as f64,
        Step::Zero => 0.0,
        Step::Negative => -h0,
        Step::Nan => f64::NAN,
        Step::Inf => f64::INFINITY,
        Step::Tiny => 1e-300,
        Step::Huge => 1e300,
        Step::Odd(f) => h0 * f,
    }
}

/// One call on both instances. Names index the variable table plus two unknown names.
#[derive(Debug, Clone)]
enum Op {
    Set(Ix, Val),
    Get(Ix),
    Enter(f64),
    Exit,
    Initialize,
    /// `step(h)` from the current time.
    Step(Step),
    /// `do_step(t, h)` at `t` = the current time plus an offset (0 mostly).
    DoStep(f64, Step),
    Snapshot,
    Restore(Ix),
    /// Restore the other instance's snapshot (a kind that does not fit).
    RestoreForeign(Ix),
    Terminate,
    Reset,
}

fn op() -> impl Strategy<Value = Op> {
    let t0 = prop_oneof![4 => Just(0.0), 1 => -10.0..10.0f64, 1 => Just(f64::NAN), 1 => Just(f64::INFINITY)];
    let dt = prop_oneof![4 => Just(0.0), 1 => -1.0..1.0f64, 1 => Just(f64::NAN)];
    prop_oneof![
        8 => (any::<u64>().prop_map(Ix), val()).prop_map(|(i, v)| Op::Set(i, v)),
        4 => any::<u64>().prop_map(Ix).prop_map(Op::Get),
        2 => t0.prop_map(Op::Enter),
        2 => Just(Op::Exit),
        3 => Just(Op::Initialize),
        10 => step().prop_map(Op::Step),
        2 => (dt, step()).prop_map(|(t, h)| Op::DoStep(t, h)),
        2 => Just(Op::Snapshot),
        2 => any::<u64>().prop_map(Ix).prop_map(Op::Restore),
        1 => any::<u64>().prop_map(Ix).prop_map(Op::RestoreForeign),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
    ]
}

/// The two instances of one sequence and their snapshots.
struct Pair<'a> {
    k: &'a Kind,
    nat: Instance,
    fmu: Instance,
    snaps: Vec<(Snapshot, Snapshot)>,
    /// Nominal step: the sample time of a sampled kind, else 1 ms.
    h0: f64,
}

/// The narrowing of the property: FMI `min` / `max` are inclusive, so an open bound of a
/// torsion variable (e.g. an inertia in (0, inf)) is exported as `min="0"` (docs/fmi.md,
/// "Export"). The FMU instance's table therefore admits the bound itself, which the
/// native instance refuses at `set`; the FMU binary refuses it when it receives it (at
/// initialization, or at once for a tunable while stepping). Such a refused `set` is
/// therefore refused by the native instance only, and the property checks what the
/// FMU side does with it in [`Pair::apply`].
fn open_bound(nat: &Instance, name: &str, x: f64, e: &Error) -> bool {
    let Some(v) = nat.spec().vars.iter().find(|v| v.name == name) else { return false };
    matches!(e, Error::OutOfRange { .. }) && ((v.min_open && x == v.min) || (v.max_open && x == v.max))
}

/// The second narrowing: a call the FMU binary answered with the FMI status Error. FMI
/// makes that status final for the instance (FMI 2.0.4 §2.1.3, FMI 3.0.2 §2.2.3: the
/// simulation must not continue; only reset, restoring an FMU state, or freeing it), while
/// the native instance refuses such a call and stays usable (a tunable parameter that
/// makes the block inconsistent, e.g. `u_min > u_max` of IP, is refused and rolled back).
/// The phase each side is left in differs too (a non-finite value found by the native
/// instance fails it; the same found inside the FMU is an error of the FMU's initialization,
/// and the instance stays in phase Initialization). So the two part there and the sequence ends.
fn fmi_error(e: &Error) -> bool {
    let m = e.to_string();
    m.contains("returned Error")
}

/// Reals bit for bit. Narrowed: integers and booleans cross the FMI layer as Int32 / Boolean,
/// which have no negative zero; a native -0 (e.g. counts of a negative zero angle) comes back as 0.
fn same_value(ty: VarType, x: f64, y: f64) -> bool {
    match ty {
        VarType::Real => x.to_bits() == y.to_bits(),
        _ => x == y || (x.is_nan() && y.is_nan()),
    }
}

fn msg<T>(r: &Result<T, Error>) -> String {
    match r {
        Ok(_) => "Ok".into(),
        Err(e) => e.to_string(),
    }
}

impl Pair<'_> {
    fn names(&self) -> Vec<String> {
        let mut n: Vec<String> = self.nat.spec().vars.iter().map(|v| v.name.to_string()).collect();
        n.push("no_such_variable".into());
        n.push(String::new());
        n
    }

    /// Apply `op` to both; `false`: the two instances part legitimately and the sequence ends.
    fn apply(&mut self, op: &Op) -> Result<bool, TestCaseError> {
        let what = format!("{} {:?}: {op:?}", self.k.kind, self.fmu.spec().kind);
        let (a, b): (Result<Option<f64>, Error>, Result<Option<f64>, Error>) = match op {
            Op::Set(i, v) => {
                let names = self.names();
                let name = &names[i.index(names.len())];
                let x = resolve(*v, self.nat.spec().vars.iter().find(|s| s.name == *name));
                let a = self.nat.set(name, x);
                if let Err(e) = &a {
                    if open_bound(&self.nat, name, x, e) {
                        return self.open_bound_set(name, x, &what);
                    }
                }
                (a.map(|()| None), self.fmu.set(name, x).map(|()| None))
            }
            Op::Get(i) => {
                let names = self.names();
                let name = &names[i.index(names.len())];
                (self.nat.get(name).map(Some), self.fmu.get(name).map(Some))
            }
            Op::Enter(t0) => {
                (self.nat.enter_initialization(*t0).map(|()| None), self.fmu.enter_initialization(*t0).map(|()| None))
            }
            Op::Exit => (self.nat.exit_initialization().map(|()| None), self.fmu.exit_initialization().map(|()| None)),
            Op::Initialize => (self.nat.initialize(0.0).map(|()| None), self.fmu.initialize(0.0).map(|()| None)),
            Op::Step(s) => {
                let h = resolve_step(*s, self.h0);
                (self.nat.step(h).map(|()| None), self.fmu.step(h).map(|()| None))
            }
            Op::DoStep(dt, s) => {
                let (now, h) = (self.fmu.time(), resolve_step(*s, self.h0));
                let t = now + dt;
                let (a, b) = (self.nat.do_step(t, h), self.fmu.do_step(t, h));
                if a.is_ok() && t.to_bits() != now.to_bits() && !self.integer_overflow() {
                    // Narrowed: `Instance::do_step` takes any finite `t` (a master keeps its own
                    // time grid), while an FMU refuses a communication point other than its
                    // current time (FMI 2.0.4 §4.2.2, FMI 3.0.2 §4.2.1; torsion's binary answers
                    // Error and names the point). The two instances part here: the sequence ends.
                    // (An integer beyond Int32 fails the FMU's evaluation first: narrowed below.)
                    let e = msg(&b);
                    prop_assert!(e.contains("currentCommunicationPoint"), "{}: the FMU answered {}", what, e);
                    return Ok(false);
                }
                (a.map(|()| None), b.map(|()| None))
            }
            Op::Snapshot => {
                self.snaps.push((self.nat.snapshot().unwrap(), self.fmu.snapshot().unwrap()));
                (Ok(None), Ok(None))
            }
            Op::Restore(i) | Op::RestoreForeign(i) if !self.snaps.is_empty() => {
                let (sa, sb) = self.snaps[i.index(self.snaps.len())].clone();
                if matches!(op, Op::Restore(_)) {
                    (self.nat.restore(&sa).map(|()| None), self.fmu.restore(&sb).map(|()| None))
                } else {
                    (self.nat.restore(&sb).map(|()| None), self.fmu.restore(&sa).map(|()| None))
                }
            }
            Op::Restore(_) | Op::RestoreForeign(_) => return Ok(true),
            Op::Terminate => (self.nat.terminate().map(|()| None), self.fmu.terminate().map(|()| None)),
            Op::Reset => {
                // The exported FMU's reset comes back with its baked start values.
                self.nat.reset();
                bake(self.k, &mut self.nat);
                self.fmu.reset();
                (Ok(None), Ok(None))
            }
        };
        if a.is_ok() && b.is_err() && self.integer_overflow() {
            // Narrowed: a native integer value outside the Int32 range (encoder counts of an
            // angle beyond ±2^31 counts) has no FMI representation; the FMU refuses to hand
            // it out (`Instance::get_integer`), and the two part there.
            let e = msg(&b);
            // (Read in `evaluate`, the error is the FMU's failed get of that value.)
            let e_ok = e.contains("does not fit a 32-bit integer") || e.contains("became non-finite (NaN)");
            prop_assert!(e_ok, "{}: the FMU answered {}", what, e);
            return Ok(false);
        }
        prop_assert_eq!(a.is_ok(), b.is_ok(), "{}: native {}, FMU {}", what, msg(&a), msg(&b));
        if a.is_ok() && self.integer_overflow() {
            // Narrowed, as above, when both accepted the call (a step or a set that only the
            // next read exposes): reading the out-of-range integer through the FMU is an error.
            let nat = self.nat.values().to_vec();
            let spec = self.nat.spec().clone();
            for (v, x) in spec.vars.iter().zip(&nat) {
                if v.ty == VarType::Integer && !(i32::MIN as f64..=i32::MAX as f64).contains(x) {
                    let r = self.fmu.get(&v.name);
                    prop_assert!(
                        r.is_err(),
                        "{}: an out-of-range integer {} read through the FMU: {:?}",
                        what,
                        v.name,
                        r
                    );
                }
            }
            return Ok(false);
        }
        if let Err(e) = &b {
            prop_assert!(!e.to_string().trim().is_empty(), "{}: an empty message", what);
            if fmi_error(e) {
                return Ok(false);
            }
        }
        let failed = self.nat.phase() == torsion_core::Phase::Failed;
        if let (Op::Get(i), Ok(Some(x)), Ok(Some(y)), false) = (op, &a, &b, failed) {
            let ty = self.nat.spec().vars[i.index(self.nat.spec().vars.len() + 2)].ty;
            prop_assert!(same_value(ty, *x, *y), "{}: got native {}, FMU {}", what, x, y);
        }
        self.same(&what, a.is_ok())?;
        Ok(true)
    }

    /// An open bound `x` refused by the native instance's `set` (see [`open_bound`]): the FMU
    /// instance either refuses it too, or accepts it and its binary refuses it at the next
    /// initialization; either way the value is then put back to the native one.
    fn open_bound_set(&mut self, name: &str, x: f64, what: &str) -> Result<bool, TestCaseError> {
        if let Err(e) = self.fmu.set(name, x) {
            if fmi_error(&e) {
                return Ok(false);
            }
            self.same(what, true)?;
            return Ok(true);
        }
        let mut probe = self.k.fmu.instantiate("probe").map_err(|e| TestCaseError::fail(e.to_string()))?;
        probe.set(name, x).map_err(|e| TestCaseError::fail(format!("{what}: probe: {e}")))?;
        let r = probe.initialize(0.0);
        prop_assert!(r.is_err(), "{}: the FMU accepted {} = {} and initialized", what, name, x);
        let back = self.nat.values()[self.nat.vr(name).unwrap() as usize];
        self.fmu.set(name, back).map_err(|e| TestCaseError::fail(format!("{what}: setting {name} back: {e}")))?;
        // The FMU instance had a parameter set (twice); set it on the native one too, so both
        // initialize again where a set parameter makes them (`Block` lifecycle, step 4).
        self.nat.set(name, back).map_err(|e| TestCaseError::fail(format!("{what}: native {name} = {back}: {e}")))?;
        self.same(what, true)?;
        Ok(true)
    }

    /// An integer value of the native instance is outside the Int32 range.
    fn integer_overflow(&self) -> bool {
        let range = i32::MIN as f64..=i32::MAX as f64;
        self.nat.spec().vars.iter().zip(self.nat.values()).any(|(v, x)| v.ty == VarType::Integer && !range.contains(x))
    }

    /// Phase, time and values after a call both accepted (`accepted`), time after any call.
    fn same(&self, what: &str, accepted: bool) -> Result<(), TestCaseError> {
        prop_assert_eq!(self.nat.time().to_bits(), self.fmu.time().to_bits(), "{}: time", what);
        if accepted {
            prop_assert_eq!(self.nat.phase(), self.fmu.phase(), "{}: phase", what);
            if self.nat.phase() == torsion_core::Phase::Failed {
                // Narrowed: the values of a failed instance are not defined by FMI (after
                // Error "the simulation cannot be continued with this FMU instance"); the
                // importer shows NaN where the native block kept, e.g., ±inf.
                return Ok(());
            }
            let (a, b) = (self.nat.values(), self.fmu.values());
            prop_assert_eq!(a.len(), b.len(), "{}: number of values", what);
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                let v = &self.nat.spec().vars[i];
                prop_assert!(same_value(v.ty, *x, *y), "{}: {} native {}, FMU {}", what, v.name, x, y);
            }
        }
        Ok(())
    }
}

/// One sequence on a fresh pair of instances of `k`.
fn sequence(k: &Kind, ops: &[Op]) -> Result<(), TestCaseError> {
    let nat = native(k);
    let fmu = k.fmu.instantiate("fuzz").map_err(|e| TestCaseError::fail(e.to_string()))?;
    let h0 = {
        let mut probe = native(k);
        probe.initialize(0.0).unwrap();
        probe.sample_time().unwrap_or(1e-3)
    };
    let mut p = Pair { k, nat, fmu, snaps: Vec::new(), h0 };
    p.same("fresh", true)?;
    for op in ops {
        if !p.apply(op)? {
            break;
        }
    }
    Ok(())
}

fn kind(v: FmiVersion, name: &str) -> &'static Kind {
    exported(v).iter().find(|k| k.kind == name).unwrap()
}

/// A pinned case: the native and the FMU-backed instance of kind `name`.
fn pair(v: FmiVersion, name: &str) -> (Instance, Instance) {
    let k = kind(v, name);
    (native(k), k.fmu.instantiate("pinned").unwrap())
}

/// `outs` of the native instance `n` and the FMU-backed `f`, bit for bit.
fn assert_same_bits(what: &str, n: &mut Instance, f: &mut Instance, outs: &[&str]) {
    for out in outs {
        let (a, b) = (n.get(out).unwrap(), f.get(out).unwrap());
        assert!(a.to_bits() == b.to_bits(), "{what}: {out} native {a}, FMU {b}");
    }
}

fn run(v: FmiVersion) {
    let kinds = exported(v);
    for k in kinds {
        let n = native(k);
        assert_eq!(
            n.spec().vars.iter().map(|v| &v.name).collect::<Vec<_>>(),
            k.fmu.spec().vars.iter().map(|v| &v.name).collect::<Vec<_>>(),
            "{}: the FMU's table has the native rows in order",
            k.kind
        );
    }
    let cfg = ProptestConfig {
        cases: cases(),
        failure_persistence: None,
        max_shrink_iters: 4096,
        ..ProptestConfig::default()
    };
    // The default run (no TORSION_FUZZ_CASES) is a fixed set of sequences (deterministic seed),
    // so `cargo test` does not depend on luck; a longer run explores new ones.
    let mut runner = if std::env::var_os("TORSION_FUZZ_CASES").is_some() {
        TestRunner::new(cfg)
    } else {
        TestRunner::new_with_rng(cfg, TestRng::deterministic_rng(RngAlgorithm::ChaCha))
    };
    let strategy = (any::<u64>().prop_map(Ix), proptest::collection::vec(op(), 1..60));
    let r = runner.run(&strategy, |(ki, ops)| sequence(&kinds[ki.index(kinds.len())], &ops));
    if let Err(e) = r {
        panic!("{v:?}: {e}");
    }
}

#[test]
fn random_call_sequences_on_imported_fmi2_fmus_match_the_native_blocks() {
    run(FmiVersion::Fmi2);
}

#[test]
fn random_call_sequences_on_imported_fmi3_fmus_match_the_native_blocks() {
    run(FmiVersion::Fmi3);
}

/// Found by this target: an encoder angle of 1.28e303 rad gives counts far outside the Int32
/// range; the FMU handed out 2147483647 (a saturated `as i32`) where the native instance reads
/// 1.6e303. Now the FMU's `GetInteger` / `GetInt32` is an error naming the variable.
#[test]
fn an_integer_output_beyond_int32_is_an_error_of_the_fmu_not_a_saturated_value() {
    for v in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        let k = kind(v, "Encoder");
        let mut i = k.fmu.instantiate("pinned").unwrap();
        i.set("phi", 1.2826398048255887e303).unwrap();
        i.enter_initialization(0.0).unwrap();
        let e = i.get("counts").err().unwrap_or_else(|| panic!("{v:?}: counts read")).to_string();
        assert!(e.contains("'counts'") && e.contains("does not fit a 32-bit integer"), "{v:?}: {e}");
        let mut n = native(k);
        n.set("phi", 1.2826398048255887e303).unwrap();
        n.enter_initialization(0.0).unwrap();
        assert!(n.get("counts").unwrap() > 1e300);
    }
}

/// Found by this target: a local that depends on the inputs (IP's `i_term` = x̂₀ at the
/// current `r`, `y`) was read from the FMU only after a step, so after setting an input it
/// kept its old value where the native instance re-evaluates it.
#[test]
fn a_local_that_depends_on_the_inputs_follows_them_between_steps() {
    for v in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        let (mut n, mut f) = pair(v, "IP");
        for i in [&mut n, &mut f] {
            i.initialize(0.0).unwrap();
            i.set("r", 1.0).unwrap();
        }
        assert_same_bits(&format!("{v:?}"), &mut n, &mut f, &["i_term"]);
        assert!(n.get("i_term").unwrap() != 0.0, "{v:?}: i_term follows r");
    }
}

/// Found by this target: after a refused restore (the FMU answered Error), restoring a good
/// snapshot sent the tunable parameters to the FMU in its Error state first, and failed.
#[test]
fn a_good_snapshot_restores_after_a_refused_one() {
    for v in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        let k = kind(v, "IP");
        let mut f = k.fmu.instantiate("pinned").unwrap();
        let early = f.snapshot().unwrap();
        f.initialize(0.0).unwrap();
        let good = f.snapshot().unwrap();
        assert!(f.restore(&early).is_err(), "{v:?}: IP has no state before initialization");
        f.restore(&good).unwrap_or_else(|e| panic!("{v:?}: {e}"));
        f.step(1e-3).unwrap_or_else(|e| panic!("{v:?}: {e}"));
    }
}

/// Found by this target: an input set before a tunable gain reached the FMU after the gain
/// (inputs go lazily, at the next evaluation), so the IP's output reflected the gain change
/// at the old error: `u` 0.0005 through the FMU against 0.001 natively.
#[test]
fn an_input_set_before_a_gain_change_reaches_the_fmu_first() {
    for v in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        let (mut n, mut f) = pair(v, "IP");
        for i in [&mut n, &mut f] {
            i.initialize(0.0).unwrap();
            i.set("r", 1.0).unwrap();
            i.set("Ki", 1.0).unwrap();
        }
        assert_same_bits(&format!("{v:?}"), &mut n, &mut f, &["u", "u_unsat", "i_term"]);
    }
}

/// Found by this target: an open bound refused natively but admitted by the FMU's inclusive
/// `min` (see [`open_bound`]) and then set back left the FMU instance to be initialized again
/// (a parameter was set) and the native one not; an input changed after a read during
/// initialization then reached the two differently (an Encoder's `w` 999.8 rad/s natively, 0
/// through the FMU). The value is now set back on both. Both follow the `Block` lifecycle
/// (step 4): initialized at the first read, an input changed later only re-evaluates, a
/// parameter set later initializes again.
#[test]
fn after_a_read_during_initialization_inputs_re_evaluate_and_parameters_re_initialize() {
    for v in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        let (mut n, mut f) = pair(v, "Encoder");
        let ts = n.get("Ts").unwrap();
        for i in [&mut n, &mut f] {
            i.enter_initialization(0.0).unwrap();
            i.get("w").unwrap();
            i.set("phi", 1.0).unwrap();
        }
        let (a, b) = (n.get("w").unwrap(), f.get("w").unwrap());
        let ppr = n.get("ppr").unwrap();
        let one_count = torsion_blocks::signal::Encoder::count(1.0, ppr) * std::f64::consts::TAU / ppr / ts;
        assert!(a == one_count && b == a, "{v:?}: w native {a}, FMU {b}, one sample of {one_count}");
        for i in [&mut n, &mut f] {
            i.set("Ts", ts).unwrap();
            i.exit_initialization().unwrap();
        }
        let (a, b) = (n.get("w").unwrap(), f.get("w").unwrap());
        assert!(a == 0.0 && b == 0.0, "{v:?}: after a parameter set w native {a}, FMU {b}");
    }
}

/// Found by this target (with the kinds beyond the first four): after a tunable parameter
/// changed, the importer read only the feedthrough outputs, so a source's `y` kept its old
/// value (Sine, amplitude 1 → 2: 0 through the FMU, 0.84 natively); it now reads every output
/// at the next evaluation. A retune to the same value re-derives a controller's state natively
/// (bumpless retuning at the current inputs), so every tunable goes to the FMU at each set;
/// and an evaluation that fails there is an error of the instance, not a stale value.
#[test]
fn after_a_retune_every_output_follows_and_a_failure_is_an_error() {
    for v in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        type Set = (&'static str, &'static [(&'static str, f64)], &'static str);
        let sets: [Set; 2] =
            [("Sine", &[("amplitude", 2.0)], "y"), ("PID2DoF", &[("r", 1e300), ("Kaw", 0.0)], "i_term")];
        for (name, set, out) in sets {
            let (mut n, mut f) = pair(v, name);
            for i in [&mut n, &mut f] {
                i.initialize(0.0).unwrap();
                i.step(1e-3).unwrap();
                for (var, x) in set {
                    i.set(var, *x).unwrap();
                }
            }
            assert_same_bits(&format!("{v:?} {name}"), &mut n, &mut f, &[out]);
        }
        let (mut n, mut f) = pair(v, "Sine");
        for i in [&mut n, &mut f] {
            i.initialize(0.0).unwrap();
            i.step(1e300).unwrap();
            i.set("freq", 1e300).unwrap();
            let e = i.get("y").unwrap_err().to_string();
            assert!(e.contains("non-finite") || e.contains("returned Error"), "{v:?}: {e}");
        }
    }
}
