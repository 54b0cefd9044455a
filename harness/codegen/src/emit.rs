//! Emission: the files of the generated crate from a [`Lowered`] system.

use crate::lower::{local, Field, Law, Lowered, Port, Unit};
use std::fmt::Write;
use torsion_kernels::controller::AntiWindup;

/// torsion's version, written into every generated file (and part of the `--compiled` cache key).
pub const TORSION_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The kernel sources vendored into every generated crate (`torsion-kernels/src/…`): the
/// generated code runs on exactly the kernels of the torsion that generated it.
pub const KERNEL_SOURCES: &[(&str, &str)] = &[
    ("lib.rs", include_str!("../../../components/kernels/src/lib.rs")),
    ("backlash.rs", include_str!("../../../components/kernels/src/backlash.rs")),
    ("chain.rs", include_str!("../../../components/kernels/src/chain.rs")),
    ("controller.rs", include_str!("../../../components/kernels/src/controller.rs")),
    ("encoder.rs", include_str!("../../../components/kernels/src/encoder.rs")),
    ("friction.rs", include_str!("../../../components/kernels/src/friction.rs")),
    ("inertia.rs", include_str!("../../../components/kernels/src/inertia.rs")),
    ("quantizer.rs", include_str!("../../../components/kernels/src/quantizer.rs")),
    ("saturation.rs", include_str!("../../../components/kernels/src/saturation.rs")),
    ("shaft.rs", include_str!("../../../components/kernels/src/shaft.rs")),
    ("sources.rs", include_str!("../../../components/kernels/src/sources.rs")),
    ("table.rs", include_str!("../../../components/kernels/src/table.rs")),
    ("two_mass.rs", include_str!("../../../components/kernels/src/two_mass.rs")),
    ("zoh.rs", include_str!("../../../components/kernels/src/zoh.rs")),
];

/// A Rust literal that reads back as exactly `x`.
pub fn lit(x: f64) -> String {
    if x.is_nan() {
        "f64::NAN".into()
    } else if x == f64::INFINITY {
        "f64::INFINITY".into()
    } else if x == f64::NEG_INFINITY {
        "f64::NEG_INFINITY".into()
    } else {
        let s = format!("{x:?}");
        if s.contains(['.', 'e', 'E']) {
            s
        } else {
            s + ".0"
        }
    }
}

fn rust_ty(dims: &[usize]) -> String {
    dims.iter().rev().fold("f64".to_string(), |t, n| format!("[{t}; {n}]"))
}

fn rust_value(dims: &[usize], values: &[f64]) -> String {
    match dims.split_first() {
        None => lit(values[0]),
        Some((n, rest)) => {
            let stride = values.len() / n;
            let items: Vec<String> = (0..*n).map(|i| rust_value(rest, &values[i * stride..(i + 1) * stride])).collect();
            format!("[{}]", items.join(", "))
        }
    }
}

fn c_decl(name: &str, dims: &[usize]) -> String {
    let mut s = format!("double {name}");
    for n in dims {
        let _ = write!(s, "[{n}]");
    }
    s
}

fn aw_name(aw: AntiWindup) -> &'static str {
    match aw {
        AntiWindup::None => "None",
        AntiWindup::Clamp => "Clamp",
        AntiWindup::BackCalculation => "BackCalculation",
    }
}

impl Unit {
    fn input(&self, var: &str) -> &str {
        &self.inputs.iter().find(|(v, _, _)| v == var).unwrap_or_else(|| panic!("{} has input {var}", self.kind)).1
    }
    fn reads_any(&self) -> bool {
        !self.reads.is_empty()
    }
    fn copy_reads(&self, out: &mut String, from: &str) {
        for var in &self.reads {
            let _ = writeln!(out, "    let {} = {from}.{var};", local(&self.id, var));
        }
    }

    /// Lines of the communication point: the locals of the read outputs.
    fn comm(&self, out: &mut String) {
        let id = &self.id;
        let k = |s: &str| format!("k_{id}__{s}");
        let _ = writeln!(out, "    // {} ({})", self.inst, self.kind);
        match self.law {
            Law::Constant => {
                for var in &self.reads {
                    let _ = writeln!(out, "    let {} = p.{id}_value;", local(id, var));
                }
            }
            Law::Step | Law::Ramp | Law::Sine => {
                for var in &self.reads {
                    let _ = writeln!(out, "    let {} = x.{id}_y;", local(id, var));
                }
            }
            Law::Controller { n, aw } => {
                let _ = writeln!(
                    out,
                    "    let {m} = controller::Mats {{ n: {n}, ad: p.{id}_ad, bd: p.{id}_bd, cd: p.{id}_cd, dd: p.{id}_dd, \
                     p: [[0.0; NX]; NX], q: p.{id}_q, pinv: [[0.0; NX]; NX], b_int: p.{id}_b_int }};",
                    m = k("m")
                );
                let _ = writeln!(
                    out,
                    "    let {l} = controller::Limits {{ u_min: p.{id}_u_min, u_max: p.{id}_u_max, aw: controller::AntiWindup::{}, kaw: p.{id}_kaw }};",
                    aw_name(aw),
                    l = k("lim")
                );
                let _ = writeln!(out, "    let {} = [{}, {}];", k("w"), self.input("r"), self.input("y"));
                let _ = writeln!(
                    out,
                    "    let {} = controller::sample(&{}, &{}, &x.{id}_x, {});",
                    k("s"),
                    k("m"),
                    k("lim"),
                    k("w")
                );
                self.copy_reads(out, &k("s"));
            }
            Law::Encoder { latch } => {
                // the count of the angle at t_k, once: do_step commits it; an input equal (bits)
                // to the one of the last do_step (stale) has the count committed then
                let phi = self.input("phi");
                if latch {
                    let _ = writeln!(out, "    let {} = encoder::count::<M>({phi}, p.{id}_ppr);", k("cnt"));
                } else {
                    let _ = writeln!(
                        out,
                        "    let {} = x.{id}_stepped != 0.0 && x.{id}_stepped_phi.to_bits() == {phi}.to_bits();",
                        k("stale")
                    );
                    let _ = writeln!(
                        out,
                        "    let {} = if {} {{ x.{id}_prev }} else {{ encoder::count::<M>({phi}, p.{id}_ppr) }};",
                        k("cnt"),
                        k("stale")
                    );
                }
                if self.reads_any() {
                    let _ =
                        writeln!(out, "    let {} = encoder::Params {{ ts: p.{id}_ts, ppr: p.{id}_ppr }};", k("ep"));
                    if latch {
                        let _ = writeln!(out, "    let ({}, {}) = (x.{id}_prev, x.{id}_prev2);", k("c"), k("c1"));
                    } else {
                        let _ = writeln!(
                            out,
                            "    let ({c}, {c1}) = if {s} {{ (x.{id}_prev, x.{id}_prev2) }} else {{ ({cnt}, x.{id}_prev) }};",
                            c = k("c"),
                            c1 = k("c1"),
                            s = k("stale"),
                            cnt = k("cnt")
                        );
                    }
                    let _ =
                        writeln!(out, "    let {} = encoder::reading(&{}, {}, {});", k("r"), k("ep"), k("c"), k("c1"));
                    self.copy_reads(out, &k("r"));
                }
            }
            Law::TwoMass => {
                let _ = writeln!(
                    out,
                    "    let {} = two_mass::Params {{ zoh: Zoh {{ ad: p.{id}_ad, bd: p.{id}_bd }}, ks: p.{id}_ks, b: p.{id}_b }};",
                    k("p")
                );
                if self.reads_any() {
                    let _ = writeln!(
                        out,
                        "    let {} = two_mass::output(&{}, &two_mass::State {{ x: x.{id}_x }});",
                        k("o"),
                        k("p")
                    );
                    self.copy_reads(out, &k("o"));
                }
            }
        }
    }

    /// Lines of the step `t → t + h` with the inputs held.
    fn advance(&self, out: &mut String) {
        let id = &self.id;
        let k = |s: &str| format!("k_{id}__{s}");
        match self.law {
            Law::Constant => {}
            Law::Step => {
                let _ = writeln!(
                    out,
                    "    x.{id}_y = sources::Step {{ t_step: p.{id}_t_step, y0: p.{id}_y0, amplitude: p.{id}_amplitude }}.value(t + p.h);"
                );
            }
            Law::Ramp => {
                let _ = writeln!(
                    out,
                    "    x.{id}_y = sources::Ramp {{ t_start: p.{id}_t_start, slope: p.{id}_slope, y0: p.{id}_y0, t_end: p.{id}_t_end }}.value(t + p.h);"
                );
            }
            Law::Sine => {
                let _ = writeln!(
                    out,
                    "    x.{id}_y = sources::Sine {{ amplitude: p.{id}_amplitude, freq: p.{id}_freq, phase: p.{id}_phase, offset: p.{id}_offset }}.value::<M>(t + p.h);"
                );
            }
            Law::Controller { .. } => {
                let _ = writeln!(
                    out,
                    "    controller::advance_sampled(&{}, &{}, &mut x.{id}_x, {}, &{});",
                    k("m"),
                    k("lim"),
                    k("w"),
                    k("s")
                );
            }
            Law::Encoder { latch } => {
                let phi = self.input("phi");
                let _ = writeln!(out, "    x.{id}_prev2 = x.{id}_prev;");
                let _ = writeln!(out, "    x.{id}_prev = {};", k("cnt"));
                if !latch {
                    let _ = writeln!(out, "    x.{id}_stepped = 1.0;");
                    let _ = writeln!(out, "    x.{id}_stepped_phi = {phi};");
                }
            }
            Law::TwoMass => {
                let _ = writeln!(out, "    let mut {} = two_mass::State {{ x: x.{id}_x }};", k("st"));
                let _ = writeln!(
                    out,
                    "    two_mass::step(&{}, &mut {}, {}, {});",
                    k("p"),
                    k("st"),
                    self.input("tau_m"),
                    self.input("tau_l")
                );
                let _ = writeln!(out, "    x.{id}_x = {}.x;", k("st"));
            }
        }
    }
}

/// Fields of a generated struct; `In` and `Out` need at least one (C has no empty structs).
struct Struct {
    rust: &'static str,
    c: &'static str,
    doc: &'static str,
    fields: Vec<Field>,
    leading_k: bool,
}

fn ports_fields(ports: &[Port]) -> Vec<Field> {
    if ports.is_empty() {
        return vec![Field {
            name: "unused".into(),
            dims: vec![],
            values: vec![0.0],
            doc: "(no ports: C needs a field)".into(),
        }];
    }
    ports
        .iter()
        .map(|p| Field { name: p.name.clone(), dims: vec![], values: vec![p.start], doc: p.doc.clone() })
        .collect()
}

fn structs(l: &Lowered) -> [Struct; 4] {
    let mut params = vec![
        Field { name: "t0".into(), dims: vec![], values: vec![l.t0], doc: "start time t0 (s)".into() },
        Field {
            name: "h".into(),
            dims: vec![],
            values: vec![l.h],
            doc: "step h (s): the time between two calls of step".into(),
        },
    ];
    params.extend(l.units.iter().flat_map(|u| u.params.iter().cloned()));
    let vars: Vec<Field> = l.units.iter().flat_map(|u| u.vars.iter().cloned()).collect();
    [
        Struct {
            rust: "Params",
            c: "params",
            doc: "Parameters (derived: discrete matrices, limits) as the description gives them.",
            fields: params,
            leading_k: false,
        },
        Struct {
            rust: "Vars",
            c: "vars",
            doc: "State: the step count k and every instance's state.",
            fields: vars,
            leading_k: true,
        },
        Struct {
            rust: "In",
            c: "in",
            doc: "Inputs of one step: the values at the current sample.",
            fields: ports_fields(&l.ins),
            leading_k: false,
        },
        Struct {
            rust: "Out",
            c: "out",
            doc: "Outputs of one step: the values at the current sample, before the step.",
            fields: ports_fields(&l.outs),
            leading_k: false,
        },
    ]
}

fn words(s: &Struct) -> usize {
    s.fields.iter().map(|f| f.values.len()).sum::<usize>() + usize::from(s.leading_k)
}

/// `src/lib.rs` of the generated crate.
pub fn lib_rs(l: &Lowered, name: &str) -> String {
    let mut o = String::new();
    let ss = structs(l);
    let _ = writeln!(o, "//! `torsion_{name}`: {} as a fixed-step schedule, generated by torsion {TORSION_VERSION} (`torsion codegen`).", l.origin);
    o.push_str(
        "//!
//! One call of [`step`] (C: `torsion_NAME_step`) is one step of `h` (`Params::h`): it takes the inputs at the
//! current sample `t_k = t0 + k h`, returns the outputs at `t_k` and advances every state to `t_{k+1}`,
//! exactly as torsion's master does (Gauss-Seidel: outputs that depend on inputs are evaluated after
//! their sources, then every instance steps with its inputs held). [`Vars::START`] and
//! [`Params::DESC`] are the values of the description at `t0`; a host may fill [`Params`] with other
//! values of the same structure (a Monte Carlo run) before stepping.
//!
//! Math: with the feature `std`, Rust's std (the platform libm) as the simulation; without it the
//! pure-Rust `libm` crate (`exp`, `tanh`, `sin` may differ from the platform's in the last bit;
//! `floor`, `round` are exact in both). No allocation, no panics on any input.
//! Do not edit: regenerate with `torsion codegen`.
#![no_std]
#![allow(clippy::all)]

#[cfg(feature = \"std\")]
extern crate std;

#[allow(unused_imports)]
use torsion_kernels::{controller, encoder, sources, two_mass, zoh::Zoh};
#[allow(unused_imports)]
use torsion_kernels::controller::NX;

/// The `Math` of the kernels: std's with the feature `std`, else the `libm` crate's.
#[cfg(feature = \"std\")]
pub type M = torsion_kernels::StdMath;
/// The `Math` of the kernels: std's with the feature `std`, else the `libm` crate's.
#[cfg(not(feature = \"std\"))]
pub type M = torsion_kernels::Libm;

"
        .replace("NAME", name)
        .as_str(),
    );
    for s in &ss {
        let _ = writeln!(o, "/// {} C: `torsion_{name}_{}`.", s.doc, s.c);
        let _ = writeln!(o, "#[repr(C)]\n#[derive(Debug, Clone, Copy, PartialEq)]\npub struct {} {{", s.rust);
        if s.leading_k {
            let _ = writeln!(o, "    /// Steps taken since t0.\n    pub k: u64,");
        }
        for f in &s.fields {
            let _ = writeln!(o, "    /// {}\n    pub {}: {},", f.doc, f.name, rust_ty(&f.dims));
        }
        let _ = writeln!(o, "}}\n");
        let _ = writeln!(o, "const _: () = assert!(core::mem::size_of::<{}>() == {} * 8);\n", s.rust, words(s));
    }
    let w: Vec<String> = ss.iter().map(|s| words(s).to_string()).collect();
    let _ = writeln!(
        o,
        "/// Sizes of `Params`, `Vars`, `In`, `Out` in 8-byte words.\nconst WORDS: [usize; 4] = [{}];\n",
        w.join(", ")
    );
    let consts = [
        ("Params", "DESC", "The parameters of the description."),
        ("Vars", "START", "The state at t0."),
        ("In", "START", "The start values of the inputs in the description."),
    ];
    for (s, (ty, c, doc)) in ss.iter().zip(consts) {
        let _ = writeln!(o, "impl {ty} {{\n    /// {doc}\n    pub const {c}: {ty} = {ty} {{");
        if s.leading_k {
            let _ = writeln!(o, "        k: 0,");
        }
        for f in &s.fields {
            let _ = writeln!(o, "        {}: {},", f.name, rust_value(&f.dims, &f.values));
        }
        let _ = writeln!(o, "    }};\n}}\n");
    }
    let _ = writeln!(o, "impl Out {{\n    /// Every output 0.\n    pub const ZERO: Out = Out {{");
    for f in &ss[3].fields {
        let _ = writeln!(o, "        {}: 0.0,", f.name);
    }
    let _ = writeln!(o, "    }};\n}}\n");
    let _ = writeln!(
        o,
        "/// Parameters and state together (C: `torsion_{name}_state`, what firmware allocates statically).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {{
    /// Parameters.
    pub p: Params,
    /// State.
    pub x: Vars,
}}

impl State {{
    /// The description at t0.
    pub const START: State = State {{ p: Params::DESC, x: Vars::START }};
}}
"
    );
    let _ = writeln!(
        o,
        "/// One step: the outputs at the current sample `t_k` into `o`, then every state to `t_{{k+1}}`.
#[inline(always)]
pub fn step(p: &Params, x: &mut Vars, i: &In, o: &mut Out) {{"
    );
    if l.units.iter().any(|u| matches!(u.law, Law::Step | Law::Ramp | Law::Sine)) {
        let _ = writeln!(o, "    let t = p.t0 + (x.k as i64 as f64) * p.h;");
    }
    if l.ins.is_empty() {
        let _ = writeln!(o, "    let _ = i;");
    }
    let _ = writeln!(o, "    // the communication point t_k");
    for u in &l.units {
        u.comm(&mut o);
    }
    let _ = writeln!(o, "    // the outputs at t_k");
    for port in &l.outs {
        let _ = writeln!(o, "    o.{} = {};", port.name, port.source);
    }
    if l.outs.is_empty() {
        let _ = writeln!(o, "    o.unused = 0.0;");
    }
    let _ = writeln!(o, "    // every instance from t_k to t_k + h, inputs held");
    for u in &l.units {
        u.advance(&mut o);
    }
    let _ = writeln!(o, "    x.k = x.k.wrapping_add(1);\n}}\n");
    let _ = writeln!(
        o,
        "/// C: set `*s` to the description at t0 (parameters and state). A null pointer is ignored.
#[no_mangle]
pub extern \"C\" fn torsion_{name}_init(s: Option<&mut State>) {{
    if let Some(s) = s {{
        *s = State::START;
    }}
}}

/// C: one step ([`step`]). Nothing happens when a pointer is null.
#[no_mangle]
pub extern \"C\" fn torsion_{name}_step(s: Option<&mut State>, i: Option<&In>, o: Option<&mut Out>) {{
    if let (Some(s), Some(i), Some(o)) = (s, i, o) {{
        step(&s.p, &mut s.x, i, o);
    }}
}}

/// C: `n` steps ([`step`] `n` times), the outputs of the last in `*o` (a host that records
/// every `n`-th step, or nothing). Nothing happens when a pointer is null.
#[no_mangle]
pub extern \"C\" fn torsion_{name}_run(s: Option<&mut State>, i: Option<&In>, o: Option<&mut Out>, n: u64) {{
    if let (Some(s), Some(i), Some(o)) = (s, i, o) {{
        let p = s.p;
        for _ in 0..n {{
            step(&p, &mut s.x, i, o);
        }}
    }}
}}

/// C: `n` steps that keep the rows of a recording: the outputs of the step at `k` (the state's
/// count before it) go to the next `Out` of `rows` when `k % every == 0` or `k == last` — the
/// recorder's grid. `rows` has room for `n / every + 2` of them; returns how many were written.
/// A host runs a long run in pieces (to look at a clock in between). Nothing happens when a
/// pointer is null or `every` is 0.
#[no_mangle]
pub extern \"C\" fn torsion_{name}_record(
    s: Option<&mut State>,
    i: Option<&In>,
    rows: *mut Out,
    n: u64,
    every: u64,
    last: u64,
) -> u64 {{
    let (Some(s), Some(i)) = (s, i) else {{ return 0 }};
    if rows.is_null() || every == 0 {{
        return 0;
    }}
    let p = s.p;
    let mut o = Out::ZERO;
    let mut m = 0u64;
    for _ in 0..n {{
        let k = s.x.k;
        step(&p, &mut s.x, i, &mut o);
        if k % every == 0 || k == last {{
            // SAFETY: the caller gives room for n / every + 2 rows (doc above), m counts them
            unsafe {{ rows.add(m as usize).write(o) }};
            m += 1;
        }}
    }}
    m
}}

/// C: the sizes of `Params`, `Vars`, `In`, `Out` in 8-byte words (for hosts that fill the structs).
#[no_mangle]
pub extern \"C\" fn torsion_{name}_words(w: Option<&mut [u64; 4]>) {{
    if let Some(w) = w {{
        *w = [WORDS[0] as u64, WORDS[1] as u64, WORDS[2] as u64, WORDS[3] as u64];
    }}
}}

/// Firmware without an own panic handler (the C static library): the generated code has no panics,
/// this is never reached. A Rust firmware crate with its own handler disables the default features.
#[cfg(all(not(feature = \"std\"), not(test), feature = \"panic-handler\"))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {{
    loop {{}}
}}

/// Hosted targets (Linux, ...) ship `core` built for unwinding, whose unwind tables name this
/// personality routine; with `panic = \"abort\"` nothing unwinds and it is never called. Bare-metal
/// targets (`target_os = \"none\"`) do not need it.
#[cfg(all(not(feature = \"std\"), not(test), feature = \"panic-handler\", not(target_os = \"none\")))]
#[no_mangle]
pub extern \"C\" fn rust_eh_personality() {{}}"
    );
    o
}

/// `include/torsion_<name>.h`.
pub fn header(l: &Lowered, name: &str) -> String {
    let guard = format!("TORSION_{}_H", name.to_ascii_uppercase());
    let mut o = String::new();
    let _ = writeln!(
        o,
        "/* torsion_{name}: {}, generated by torsion {TORSION_VERSION} (torsion codegen). Do not edit.
 *
 * One call of torsion_{name}_step is one step of h (s.p.h s): it takes the inputs at the current sample
 * t_k, writes the outputs at t_k and advances the state to t_k + h. torsion_{name}_init sets the
 * parameters and the state of the description at t0. All structs are complete: allocate them statically.
 */
#ifndef {guard}
#define {guard}

#include <stdint.h>

#ifndef TORSION_STATIC_ASSERT
#ifdef __cplusplus
#define TORSION_STATIC_ASSERT static_assert
#else
#define TORSION_STATIC_ASSERT _Static_assert
#endif
#endif

#ifdef __cplusplus
extern \"C\" {{
#endif
",
        l.origin
    );
    for s in structs(l) {
        let _ = writeln!(o, "/* {} */\ntypedef struct torsion_{name}_{} {{", s.doc, s.c);
        if s.leading_k {
            let _ = writeln!(o, "    uint64_t k; /* steps taken since t0 */");
        }
        for f in &s.fields {
            let _ = writeln!(o, "    {}; /* {} */", c_decl(&f.name, &f.dims), f.doc.replace("*/", "* /"));
        }
        let _ = writeln!(o, "}} torsion_{name}_{};", s.c);
        let _ = writeln!(
            o,
            "TORSION_STATIC_ASSERT(sizeof(torsion_{name}_{}) == {} * 8, \"torsion_{name}_{}: layout of the generated Rust struct\");\n",
            s.c,
            words(&s),
            s.c
        );
    }
    let _ = writeln!(
        o,
        "/* Parameters and state: what firmware allocates statically. */
typedef struct torsion_{name}_state {{
    torsion_{name}_params p;
    torsion_{name}_vars x;
}} torsion_{name}_state;

/* Set *s to the parameters and the state of the description at t0. */
void torsion_{name}_init(torsion_{name}_state *s);

/* One step: outputs at the current sample t_k into *out, then the state to t_k + h. */
void torsion_{name}_step(torsion_{name}_state *s, const torsion_{name}_in *in, torsion_{name}_out *out);

/* n steps, the outputs of the last into *out (for hosts that record every n-th step, or nothing). */
void torsion_{name}_run(torsion_{name}_state *s, const torsion_{name}_in *in, torsion_{name}_out *out, uint64_t n);

/* n steps keeping the rows of a recording: the outputs of the step at k (s->x.k before it) go to the
 * next element of rows when k % every == 0 or k == last; rows has room for n / every + 2 of them.
 * Returns how many were written. */
uint64_t torsion_{name}_record(torsion_{name}_state *s, const torsion_{name}_in *in, torsion_{name}_out *rows,
                               uint64_t n, uint64_t every, uint64_t last);

/* The sizes of params, vars, in, out in 8-byte words (for hosts that fill the structs themselves). */
void torsion_{name}_words(uint64_t words[4]);

#ifdef __cplusplus
}}
#endif

#endif /* {guard} */"
    );
    o
}

/// `Cargo.toml` of the generated crate.
pub fn cargo_toml(name: &str, origin: &str) -> String {
    format!(
        "# Generated by torsion {TORSION_VERSION} (torsion codegen) from {origin}.
[package]
name = \"torsion-{name}\"
version = \"{TORSION_VERSION}\"
edition = \"2021\"
publish = false
description = \"torsion_{name}: generated fixed-step code (no_std, no allocation) with a C API\"

[lib]
name = \"torsion_{name}\"
path = \"src/lib.rs\"
crate-type = [\"staticlib\", \"rlib\"]

[features]
default = [\"panic-handler\"]
# Rust's std math (the platform libm): bit for bit the simulation's transcendental functions.
std = [\"torsion-kernels/std\"]
# A panic handler for the C static library (never reached); Rust firmware with its own disables it.
panic-handler = []

[dependencies]
torsion-kernels = {{ path = \"torsion-kernels\", features = [\"libm\"] }}

[profile.release]
panic = \"abort\"
codegen-units = 1

[profile.dev]
panic = \"abort\"

# its own workspace, wherever the folder is put
[workspace]
"
    )
}

/// `torsion-kernels/Cargo.toml` of the vendored kernels.
pub fn kernels_toml() -> String {
    format!(
        "# torsion's kernels, vendored by torsion {TORSION_VERSION} (torsion codegen).
[package]
name = \"torsion-kernels\"
version = \"{TORSION_VERSION}\"
edition = \"2021\"
license = \"MIT OR Apache-2.0\"
publish = false
description = \"torsion's block equations as no_std, allocation-free kernels\"

[features]
default = []
std = []
libm = [\"dep:libm\"]

[dependencies]
libm = {{ version = \"0.2.15\", optional = true }}
"
    )
}
