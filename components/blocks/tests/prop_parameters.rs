//! Property test of every block kind (issue 14; docs/reliability.md, "Blocks"): random parameters
//! inside the declared ranges either configure (and then a run of random bounded inputs gives
//! finite outputs) or are refused with a message naming the variable; values outside the ranges
//! (and NaN, ±inf) are refused at `set`; parameters and inputs at extremes of magnitude inside
//! the ranges (1e-300 … 1e300) run, or stop with an error naming the instance.
//!
//! `cargo test` runs 24 cases per kind set; `TORSION_FUZZ_CASES=2000 cargo test -p torsion-blocks
//! --test prop_parameters` runs longer.

use proptest::prelude::*;
use torsion_blocks::{kinds, Arg, Args};
use torsion_core::{Causality, Instance, VarSpec, VarType};

fn cases() -> u32 {
    std::env::var("TORSION_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(24)
}

/// A small deterministic generator (xorshift64*), seeded by proptest.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
}

fn args_for(kind: &str, structural: &[(&str, &str)]) -> Args {
    let mut a = Args::new();
    if structural.iter().any(|(n, _)| *n == "table") {
        a.insert("table".into(), Arg::Table(vec![(0.0, 0.0), (0.5, 1.0), (1.0, -1.0)]));
    }
    let _ = kind;
    a
}

/// A value inside `v`'s declared range: uniform on a finite range, log-uniform in [1e-4, 1e4]
/// (times the bound's scale) on a half-infinite one, whole for integers, 0/1 for booleans.
fn inside(v: &VarSpec, r: &mut Rng) -> f64 {
    let x = match (v.min.is_finite(), v.max.is_finite()) {
        (true, true) => r.uniform(v.min, v.max),
        (true, false) => v.min + 10f64.powf(r.uniform(-4.0, 4.0)) * v.min.abs().max(1.0),
        (false, true) => v.max - 10f64.powf(r.uniform(-4.0, 4.0)) * v.max.abs().max(1.0),
        (false, false) => {
            let m = 10f64.powf(r.uniform(-4.0, 4.0));
            if r.unit() < 0.5 {
                -m
            } else {
                m
            }
        }
    };
    let x = match v.ty {
        VarType::Boolean => f64::from(u8::from(r.unit() < 0.5)),
        VarType::Integer => x.round().clamp(v.min.ceil().max(-1e9), v.max.floor().min(1e9)),
        VarType::Real => x,
    };
    if v.admits(x) {
        x
    } else {
        v.start
    }
}

/// A value inside `v`'s declared range at an extreme of magnitude: log-uniform in
/// [1e-300, 1e300] (times the bound's scale) on a half-infinite range, the bounds themselves
/// or next to them on a finite one.
fn extreme(v: &VarSpec, r: &mut Rng) -> f64 {
    let m = 10f64.powf(r.uniform(-300.0, 300.0));
    let x = match (v.min.is_finite(), v.max.is_finite()) {
        (true, true) => match r.next() % 3 {
            0 => v.min,
            1 => v.max,
            _ => r.uniform(v.min, v.max),
        },
        (true, false) => v.min + m * v.min.abs().max(1.0),
        (false, true) => v.max - m * v.max.abs().max(1.0),
        (false, false) => {
            if r.unit() < 0.5 {
                -m
            } else {
                m
            }
        }
    };
    let x = match v.ty {
        VarType::Real => x,
        _ => x.round().clamp(v.min.ceil().max(-1e9), v.max.floor().min(1e9)),
    };
    if v.admits(x) {
        x
    } else {
        v.start
    }
}

/// Extreme in-range parameters (see [`extreme`]): set, initialize and 20 steps either succeed
/// with finite values or stop with an error naming the instance, never a panic or a hang
/// (found this way: a ZOH matrix exponential that never returned, `b/Jm` ≈ 1e310).
fn check_kind_extreme(kind: &str, structural: &[(&str, &str)], r: &mut Rng) -> Result<(), TestCaseError> {
    let mut inst = Instance::new("b", torsion_blocks::create(kind, &args_for(kind, structural)).unwrap());
    let vars: Vec<VarSpec> = inst.spec().vars.to_vec();
    let named = |e: torsion_core::Error| {
        let m = e.to_string();
        if m.contains("'b'") {
            Ok(())
        } else {
            Err(TestCaseError::fail(format!("{kind}: {m}")))
        }
    };
    for v in vars.iter().filter(|v| v.causality == Causality::Parameter) {
        if r.unit() < 0.5 {
            let x = extreme(v, r);
            if let Err(e) = inst.set(&v.name, x) {
                return named(e);
            }
        }
    }
    if let Err(e) = inst.initialize(0.0) {
        return named(e);
    }
    let h = inst.sample_time().unwrap_or(1e-3);
    for _ in 0..20 {
        for v in vars.iter().filter(|v| v.causality == Causality::Input) {
            let x = if r.unit() < 0.5 { extreme(v, r) } else { inside(v, r) };
            if let Err(e) = inst.set(&v.name, x) {
                return named(e);
            }
        }
        if let Err(e) = inst.step(h) {
            return named(e);
        }
        let bad = inst.values().iter().position(|x| !x.is_finite());
        prop_assert!(bad.is_none(), "{kind}: {} non-finite after an accepted step", vars[bad.unwrap_or(0)].name);
    }
    Ok(())
}

fn check_kind(kind: &str, structural: &[(&str, &str)], r: &mut Rng) -> Result<(), TestCaseError> {
    let block =
        torsion_blocks::create(kind, &args_for(kind, structural)).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let mut inst = Instance::new("b", block);
    let vars: Vec<VarSpec> = inst.spec().vars.to_vec();
    // out of range, NaN and inf are refused at set
    for v in vars.iter().filter(|v| v.causality == Causality::Parameter) {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, v.min - 1.0 - v.min.abs(), v.max + 1.0 + v.max.abs()] {
            if !bad.is_finite() || !v.admits(bad) {
                let e = inst.set(&v.name, bad);
                prop_assert!(e.is_err(), "{kind}.{} = {bad} accepted", v.name);
                let m = e.unwrap_err().to_string();
                prop_assert!(m.contains(v.name.as_ref()), "{kind}: {m}");
            }
        }
        if v.min_open && v.min.is_finite() {
            prop_assert!(inst.set(&v.name, v.min).is_err(), "{kind}.{} = open bound {} accepted", v.name, v.min);
        }
    }
    // random in-range parameters: configured, or refused with a message naming the instance
    let mut inst = Instance::new("b", torsion_blocks::create(kind, &args_for(kind, structural)).unwrap());
    for v in vars.iter().filter(|v| v.causality == Causality::Parameter) {
        let x = inside(v, r);
        if let Err(e) = inst.set(&v.name, x) {
            let m = e.to_string();
            prop_assert!(m.contains("'b'") && !m.is_empty(), "{kind}.{} = {x}: {m}", v.name);
            return Ok(());
        }
    }
    if let Err(e) = inst.initialize(0.0) {
        let m = e.to_string();
        prop_assert!(m.contains("'b'"), "{kind}: {m}");
        return Ok(());
    }
    let h = inst.sample_time().unwrap_or(1e-3);
    let inputs: Vec<&VarSpec> = vars.iter().filter(|v| v.causality == Causality::Input).collect();
    for _ in 0..200 {
        for v in &inputs {
            let x = if v.ty == VarType::Real { r.uniform(-10.0, 10.0).clamp(v.min, v.max) } else { inside(v, r) };
            inst.set(&v.name, x).map_err(|e| TestCaseError::fail(format!("{kind}: input {} = {x}: {e}", v.name)))?;
        }
        if let Err(e) = inst.step(h) {
            let params: Vec<String> = vars
                .iter()
                .filter(|v| v.causality == Causality::Parameter)
                .map(|v| format!("{}={}", v.name, inst.values()[inst.spec().vr(&v.name).unwrap() as usize]))
                .collect();
            return Err(TestCaseError::fail(format!(
                "{kind} ({}): a run with in-range parameters failed: {e}",
                params.join(" ")
            )));
        }
        let bad = inst.values().iter().position(|x| !x.is_finite());
        prop_assert!(bad.is_none(), "{kind}: {} non-finite", vars[bad.unwrap_or(0)].name);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn every_kind_takes_in_range_parameters_and_refuses_the_rest(seed in any::<u64>()) {
        let mut r = Rng(seed | 1);
        for k in kinds() {
            check_kind(k.kind, k.structural, &mut r)?;
        }
    }

    #[test]
    fn every_kind_takes_extreme_in_range_parameters_or_refuses_them_by_name(seed in any::<u64>()) {
        let mut r = Rng(seed | 1);
        for k in kinds() {
            check_kind_extreme(k.kind, k.structural, &mut r)?;
        }
    }
}
