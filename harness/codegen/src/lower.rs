//! Lowering: a [`SystemDesc`] built by the master, taken at `t0`, into the units of the
//! generated step — each instance's kernel, its parameter and state fields with their values,
//! the expressions that feed its inputs and the outputs somebody reads.
//!
//! The numbers come from the master itself: the system is built (every check of the master,
//! initialization and the communication point at `t0`), its snapshot gives each instance's values
//! and internal state at `t0`, and the derived parameters (controller matrices, ZOH matrices) are
//! those of a block of the same kind configured with the same values — the very numbers the
//! interpreted run steps with.

use crate::error::CodegenError;
use std::collections::BTreeSet;
use torsion_blocks::control::{Controller, Ipd, Law as ControlLaw, Pid2Dof, Pid2DofKind};
use torsion_blocks::plant::TwoMass;
use torsion_core::{Block, BlockSpec, Causality};
use torsion_kernels::controller::{AntiWindup, NX};
use torsion_master::{Coupling, Kind, SystemDesc};

/// The block kinds torsion codegen lowers.
pub const SUPPORTED: &[&str] =
    &["Constant", "Step", "Ramp", "Sine", "IP", "MIP", "MIPD", "PI2DoF", "PID2DoF", "Encoder", "TwoMass"];

/// A number or array of numbers in a generated struct (row-major values).
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Field name (a C and Rust identifier).
    pub name: String,
    /// Array dimensions; empty for a scalar.
    pub dims: Vec<usize>,
    /// Values, row-major, `dims.iter().product()` of them.
    pub values: Vec<f64>,
    /// One-line meaning with unit.
    pub doc: String,
}

impl Field {
    fn scalar(name: String, x: f64, doc: impl Into<String>) -> Self {
        Field { name, dims: vec![], values: vec![x], doc: doc.into() }
    }
    fn array(name: String, dims: &[usize], values: Vec<f64>, doc: impl Into<String>) -> Self {
        debug_assert_eq!(values.len(), dims.iter().product::<usize>());
        Field { name, dims: dims.to_vec(), values, doc: doc.into() }
    }
}

/// What a unit computes with (one kernel of `torsion-kernels`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// `Constant`: `y = value`.
    Constant,
    /// `Step` (`sources::Step`).
    Step,
    /// `Ramp` (`sources::Ramp`).
    Ramp,
    /// `Sine` (`sources::Sine`, `sin` of the `Math` in use).
    Sine,
    /// A sampled controller (`controller::sample`/`advance`) with `n` states and scheme `aw`.
    Controller {
        /// States in use (1 or 2).
        n: usize,
        /// Anti-windup scheme.
        aw: AntiWindup,
    },
    /// `Encoder` (`encoder::count`/`reading`) with the block's timing; latched or feedthrough.
    Encoder {
        /// `latch = 1`: outputs of the previous sample.
        latch: bool,
    },
    /// `TwoMass` (`two_mass::output`/`step`).
    TwoMass,
}

impl Law {
    /// Whether some output depends directly on an input (evaluated after its sources).
    pub fn feedthrough(self) -> bool {
        matches!(self, Law::Controller { .. } | Law::Encoder { latch: false })
    }
}

/// One instance of the generated step.
#[derive(Debug, Clone)]
pub struct Unit {
    /// Instance name in the description.
    pub inst: String,
    /// Its identifier (fields `{id}_…`).
    pub id: String,
    /// Block kind.
    pub kind: String,
    /// Kernel.
    pub law: Law,
    /// Parameter fields (`Params`).
    pub params: Vec<Field>,
    /// State fields (`Vars`).
    pub vars: Vec<Field>,
    /// Input variable → Rust expression of its value at the communication point, and the
    /// instance whose output it is (none: an input of the step).
    pub inputs: Vec<(String, String, Option<String>)>,
    /// Outputs (and the local `i_term`) somebody reads: computed as locals `v_{id}__{var}`.
    pub reads: BTreeSet<String>,
    /// Recorded parameters and locals (constant without scripted changes), as fields of `params`
    /// after the kernel's.
    pub consts: Vec<String>,
}

/// A field of `In` or `Out`.
#[derive(Debug, Clone, PartialEq)]
pub struct Port {
    /// Field name.
    pub name: String,
    /// `In`: the start value in the description. `Out`: unused (0).
    pub start: f64,
    /// `In`: the variable path it feeds; `Out`: the Rust expression written to it.
    pub source: String,
    /// The variable path (`instance.variable`) and unit.
    pub doc: String,
}

/// The lowered system.
#[derive(Debug, Clone)]
pub struct Lowered {
    /// Base step `h` (s): for `--only`, the instance's sample time or step.
    pub h: f64,
    /// Start time `t0` (s).
    pub t0: f64,
    /// Units in evaluation order.
    pub units: Vec<Unit>,
    /// Inputs of the step (unconnected inputs of the instances).
    pub ins: Vec<Port>,
    /// Outputs of the step (the recording, or every output).
    pub outs: Vec<Port>,
    /// What the crate was made from, for its documentation.
    pub origin: String,
}

/// `s` as a part of an identifier: characters other than ASCII letters, digits and `_` become
/// `_`, a leading digit gets a `_` before it.
pub fn ident_part(s: &str) -> String {
    let mut id: String = s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
    if id.is_empty() || id.starts_with(|c: char| c.is_ascii_digit()) {
        id.insert(0, '_');
    }
    id
}

/// `s` as a field name of its own: [`ident_part`], and a C or Rust keyword gets a `_` after it.
pub fn ident(s: &str) -> String {
    let mut id = ident_part(s);
    if KEYWORDS.contains(&id.as_str()) {
        id.push('_');
    }
    id
}

const KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for", "if", "impl", "in",
    "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return", "self", "Self", "static", "struct", "super",
    "trait", "true", "type", "unsafe", "use", "where", "while", "async", "await", "dyn", "abstract", "become", "box",
    "do", "final", "macro", "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen", "auto", "case",
    "char", "default", "double", "float", "goto", "int", "long", "register", "short", "signed", "sizeof", "switch",
    "typedef", "union", "unsigned", "void", "volatile", "inline", "restrict", "bool", "unused",
];

fn unsupported(what: impl Into<String>, why: impl Into<String>) -> CodegenError {
    CodegenError::Unsupported { what: what.into(), why: why.into() }
}

/// Lower `desc` (every instance, or only instance `only`) at its start time.
pub fn lower(desc: &SystemDesc, only: Option<&str>) -> Result<Lowered, CodegenError> {
    for d in &desc.instances {
        match &d.kind {
            Kind::Fmu(path) => return Err(CodegenError::Fmu { instance: d.name.clone(), path: path.clone() }),
            Kind::Block(k) if !SUPPORTED.contains(&k.as_str()) => {
                return Err(CodegenError::UnsupportedKind {
                    instance: d.name.clone(),
                    kind: k.clone(),
                    supported: SUPPORTED.join(", "),
                })
            }
            Kind::Block(_) => {}
        }
    }
    if let Some(name) = only {
        if desc.index(name).is_err() {
            let known = desc.instances.iter().map(|i| i.name.as_str()).collect::<Vec<_>>().join(", ");
            return Err(CodegenError::UnknownOnly { name: name.to_string(), known });
        }
    } else {
        if desc.coupling != Coupling::GaussSeidel {
            return Err(unsupported(
                "coupling \"jacobi\"",
                "the generated step has the Gauss-Seidel schedule; use coupling \"gauss_seidel\"",
            ));
        }
        if !desc.changes.is_empty() {
            return Err(unsupported(
                "scripted changes (\"changes\")",
                "the generated step has no schedule of parameter changes; set the parameters in the Params struct",
            ));
        }
    }
    let mut sys = desc.build()?;
    let snap = sys.snapshot()?;
    let h = desc.base_step;
    let mut units = Vec::new();
    for (i, d) in desc.instances.iter().enumerate() {
        if only.is_some_and(|n| n != d.name) {
            continue;
        }
        let rate = sys.rate(&d.name).unwrap_or(1);
        if only.is_none() && rate != 1 {
            return Err(unsupported(
                format!("instance '{}' at rate {rate}", d.name),
                "the generated step is single-rate: every instance steps at the base step (a multi-rate schedule is \
                 not generated yet; use --only for a sampled controller)",
            ));
        }
        let inst = sys.instance(&d.name).expect("built from this description");
        let s = &snap.instances[i];
        units.push(lower_unit(&d.name, inst.kind(), inst.spec(), &s.values, &s.internal, rate as f64 * h)?);
    }
    let (ins, outs) = match only {
        Some(name) => ports_only(&mut units, sys.instance(name).expect("checked").spec())?,
        None => ports_system(desc, &mut units, &sys)?,
    };
    let order = eval_order(&units)?;
    let mut units_sorted: Vec<Unit> = order.into_iter().map(|j| units[j].clone()).collect();
    units_sorted.shrink_to_fit();
    let origin = match (only, &desc.title) {
        (Some(n), _) => format!("instance '{n}' of the description"),
        (None, Some(t)) => format!("the description \"{t}\""),
        (None, None) => "the description".to_string(),
    };
    let h_step = match only {
        Some(_) => units_sorted[0].step_h(h),
        None => h,
    };
    Ok(Lowered { h: h_step, t0: desc.start_time, units: units_sorted, ins, outs, origin })
}

/// The values of `desc` for the lowering `l` of a description of the same structure: the words
/// of `torsion_<name>_state` (`t0`, `h`, the parameters, `k` = 0, the state) and of `In` (the
/// start values), as [`lower`] gives them, without the names, ports and order `l` already has —
/// what a Monte Carlo row needs. Errors: the master's, or [`CodegenError::Unsupported`] when
/// `desc` does not have the structure of `l` (other instances, kinds, laws or fields).
pub fn state_words(desc: &SystemDesc, l: &Lowered) -> Result<(Vec<f64>, Vec<f64>), CodegenError> {
    let other = |why: String| unsupported("a description of another structure", why);
    if desc.coupling != Coupling::GaussSeidel || !desc.changes.is_empty() || desc.instances.len() != l.units.len() {
        return Err(other("its coupling, changes or instances differ".into()));
    }
    let mut sys = desc.build()?;
    let snap = sys.snapshot()?;
    let h = desc.base_step;
    let mut state = vec![desc.start_time, h];
    let mut vars = Vec::new();
    for u in &l.units {
        let i = desc.index(&u.inst).map_err(|_| other(format!("no instance '{}'", u.inst)))?;
        let inst = sys.instance(&u.inst).expect("built from this description");
        if inst.kind() != u.kind || sys.rate(&u.inst).unwrap_or(1) != 1 {
            return Err(other(format!("instance '{}' is of kind {} or at another rate", u.inst, inst.kind())));
        }
        let s = &snap.instances[i];
        let v = lower_unit(&u.inst, inst.kind(), inst.spec(), &s.values, &s.internal, h)?;
        if v.law != u.law || v.params.len() + u.consts.len() != u.params.len() || v.vars.len() != u.vars.len() {
            return Err(other(format!("instance '{}' has another law or other fields", u.inst)));
        }
        state.extend(v.params.iter().flat_map(|f| f.values.iter().copied()));
        state.extend(u.consts.iter().map(|var| get(inst.spec(), inst.values(), var)));
        vars.extend(v.vars.iter().flat_map(|f| f.values.iter().copied()));
    }
    state.push(0.0); // k = 0 (the u64 0 and the f64 0.0 have the same bits)
    state.extend(vars);
    let mut ins = Vec::with_capacity(l.ins.len());
    for p in &l.ins {
        let (i, var) = p.source.split_once('.').expect("instance.variable");
        let inst = sys.instance(i).ok_or_else(|| other(format!("no instance '{i}'")))?;
        ins.push(get(inst.spec(), inst.values(), var));
    }
    Ok((state, ins))
}

impl Unit {
    fn step_h(&self, h: f64) -> f64 {
        self.params.iter().find(|f| f.name == format!("{}_h", self.id)).map_or(h, |f| f.values[0])
    }
}

/// Evaluation order: units without feedthrough first (their outputs are final at the
/// communication point), then each feedthrough unit once the units feeding it are placed.
fn eval_order(units: &[Unit]) -> Result<Vec<usize>, CodegenError> {
    let mut placed = vec![false; units.len()];
    let mut order = Vec::new();
    let feeds = |u: &Unit, j: usize| u.inputs.iter().any(|(_, _, src)| src.as_deref() == Some(units[j].inst.as_str()));
    while order.len() < units.len() {
        let next = (0..units.len()).find(|&i| {
            !placed[i]
                && (!units[i].law.feedthrough()
                    || (0..units.len()).all(|j| j == i || placed[j] || !feeds(&units[i], j)))
        });
        let Some(i) = next else {
            return Err(unsupported("an algebraic loop", "the master refuses it too"));
        };
        placed[i] = true;
        order.push(i);
    }
    Ok(order)
}

fn get(spec: &BlockSpec, v: &[f64], name: &str) -> f64 {
    v[spec.vr(name).unwrap_or_else(|| panic!("{} has a variable {name}", spec.kind)) as usize]
}

fn lower_unit(
    inst: &str,
    kind: &str,
    spec: &BlockSpec,
    v: &[f64],
    internal: &[f64],
    h: f64,
) -> Result<Unit, CodegenError> {
    let id = ident_part(inst);
    let f = |n: &str| format!("{id}_{n}");
    let val = |n: &str| get(spec, v, n);
    let block_err = |source| CodegenError::Block { instance: inst.to_string(), source };
    let (law, params, vars) = match kind {
        "Constant" => (Law::Constant, vec![Field::scalar(f("value"), val("value"), "output value")], vec![]),
        "Step" => (
            Law::Step,
            vec![
                Field::scalar(f("t_step"), val("t_step"), "step instant (s)"),
                Field::scalar(f("y0"), val("y0"), "value before the step"),
                Field::scalar(f("amplitude"), val("amplitude"), "height of the step"),
            ],
            vec![Field::scalar(f("y"), val("y"), "output at the current point")],
        ),
        "Ramp" => (
            Law::Ramp,
            vec![
                Field::scalar(f("t_start"), val("t_start"), "start of the ramp (s)"),
                Field::scalar(f("slope"), val("slope"), "slope (per s)"),
                Field::scalar(f("y0"), val("y0"), "value before t_start"),
                Field::scalar(f("t_end"), val("t_end"), "end of the ramp (s)"),
            ],
            vec![Field::scalar(f("y"), val("y"), "output at the current point")],
        ),
        "Sine" => (
            Law::Sine,
            vec![
                Field::scalar(f("amplitude"), val("amplitude"), "amplitude"),
                Field::scalar(f("freq"), val("freq"), "frequency (Hz)"),
                Field::scalar(f("phase"), val("phase"), "phase at t = 0 (rad)"),
                Field::scalar(f("offset"), val("offset"), "mean value"),
            ],
            vec![Field::scalar(f("y"), val("y"), "output at the current point")],
        ),
        "IP" | "MIP" | "MIPD" | "PI2DoF" | "PID2DoF" => {
            let (m, lim) = match kind {
                "IP" => ctrl_params(Ipd::new(torsion_design::Controller::Ip), v),
                "MIP" => ctrl_params(Ipd::new(torsion_design::Controller::Mip), v),
                "MIPD" => ctrl_params(Ipd::new(torsion_design::Controller::Mipd), v),
                "PI2DoF" => ctrl_params(Pid2Dof::new(Pid2DofKind::Pi), v),
                _ => ctrl_params(Pid2Dof::new(Pid2DofKind::Pid), v),
            }
            .map_err(block_err)?;
            let flat = |rows: &[&[f64]]| rows.iter().flat_map(|r| r.iter().copied()).collect::<Vec<f64>>();
            let mut x = [0.0; NX];
            x[..m.n].copy_from_slice(&internal[..m.n]);
            (
                Law::Controller { n: m.n, aw: lim.aw },
                vec![
                    Field::scalar(
                        f("h"),
                        val("Ts"),
                        format!(
                            "sample time Ts (s): one step is one sample; compiled in: {} state(s), anti-windup {}",
                            m.n,
                            match lim.aw {
                                AntiWindup::None => "none (aw = 0)",
                                AntiWindup::Clamp => "conditional integration (aw = 1)",
                                AntiWindup::BackCalculation => "back-calculation (aw = 2, gain kaw)",
                            }
                        ),
                    ),
                    Field::array(f("ad"), &[NX, NX], flat(&[&m.ad[0], &m.ad[1]]), "discrete Ad"),
                    Field::array(f("bd"), &[NX, 3], flat(&[&m.bd[0], &m.bd[1]]), "discrete Bd, columns r, y, c"),
                    Field::array(f("cd"), &[NX], m.cd.to_vec(), "discrete Cd"),
                    Field::array(f("dd"), &[2], m.dd.to_vec(), "discrete Dd, columns r, y"),
                    Field::array(f("q"), &[NX, 2], flat(&[&m.q[0], &m.q[1]]), "Q of x^ = P xd + Q w (row 0: i_term)"),
                    Field::array(f("b_int"), &[2], m.b_int.to_vec(), "integrator input row [Ki, -Ki]"),
                    Field::scalar(f("u_min"), lim.u_min, "lower output limit (N.m)"),
                    Field::scalar(f("u_max"), lim.u_max, "upper output limit (N.m)"),
                    Field::scalar(f("kaw"), lim.kaw, "back-calculation gain (1/s)"),
                ],
                vec![Field::array(f("x"), &[NX], x.to_vec(), "discrete controller state xd")],
            )
        }
        "Encoder" => {
            let latch = internal.len() == 2;
            let mut vars = vec![
                Field::scalar(f("prev"), internal[0], "count of the latest sample"),
                Field::scalar(f("prev2"), internal[1], "count of the sample before"),
            ];
            if !latch {
                vars.push(Field::scalar(f("stepped"), internal[2], "1 once stepped"));
                vars.push(Field::scalar(f("stepped_phi"), internal[3], "angle of the latest sample (rad)"));
            }
            (
                Law::Encoder { latch },
                vec![
                    Field::scalar(f("ts"), val("Ts"), "sample time Ts (s)"),
                    Field::scalar(f("ppr"), val("ppr"), "counts per revolution"),
                ],
                vars,
            )
        }
        "TwoMass" => {
            let mut b = TwoMass::new();
            b.configure(v).map_err(block_err)?;
            let p = b.kernel_params(h).map_err(block_err)?;
            let ad = p.zoh.ad.iter().flatten().copied().collect();
            let bd = p.zoh.bd.iter().flatten().copied().collect();
            (
                Law::TwoMass,
                vec![
                    Field::array(f("ad"), &[4, 4], ad, "ZOH Phi for the base step"),
                    Field::array(f("bd"), &[4, 2], bd, "ZOH Gamma, columns tau_m, tau_l"),
                    Field::scalar(f("ks"), p.ks, "shaft stiffness Ks (N.m/rad)"),
                    Field::scalar(f("b"), p.b, "shaft damping b (N.m.s/rad)"),
                ],
                vec![Field::array(f("x"), &[4], internal.to_vec(), "state [phi_m, phi_m - phi_l, w_m, w_l]")],
            )
        }
        _ => unreachable!("checked against SUPPORTED"),
    };
    Ok(Unit {
        inst: inst.to_string(),
        id,
        kind: kind.to_string(),
        law,
        params,
        vars,
        inputs: vec![],
        reads: BTreeSet::new(),
        consts: vec![],
    })
}

fn ctrl_params<K: ControlLaw>(
    mut c: Controller<K>,
    v: &[f64],
) -> Result<(torsion_kernels::controller::Mats, torsion_kernels::controller::Limits), torsion_core::BlockError> {
    c.configure(v)?;
    Ok((*c.mats(), *c.limits()))
}

/// The local holding output `var` of unit `id` at the communication point.
pub fn local(id: &str, var: &str) -> String {
    format!("v_{id}__{var}")
}

fn names_of(spec: &BlockSpec, c: Causality) -> Vec<String> {
    spec.vars.iter().filter(|v| v.causality == c).map(|v| v.name.to_string()).collect()
}

fn unit_of<'a>(units: &'a mut [Unit], inst: &str) -> &'a mut Unit {
    units.iter_mut().find(|u| u.inst == inst).expect("every instance is a unit")
}

/// `--only`: the instance's inputs are the step's inputs, its outputs the step's outputs.
fn ports_only(units: &mut [Unit], spec: &BlockSpec) -> Result<(Vec<Port>, Vec<Port>), CodegenError> {
    let u = &mut units[0];
    let mut ins = Vec::new();
    for var in names_of(spec, Causality::Input) {
        let name = ident(&var);
        u.inputs.push((var.clone(), format!("i.{name}"), None));
        ins.push(Port { name, start: 0.0, source: format!("{}.{var}", u.inst), doc: doc_of(spec, &var, &u.inst) });
    }
    let mut outs = Vec::new();
    for var in names_of(spec, Causality::Output) {
        u.reads.insert(var.clone());
        outs.push(Port { name: ident(&var), start: 0.0, source: local(&u.id, &var), doc: doc_of(spec, &var, &u.inst) });
    }
    unique("input", &ins)?;
    unique("output", &outs)?;
    Ok((ins, outs))
}

fn doc_of(spec: &BlockSpec, var: &str, inst: &str) -> String {
    let v = spec.var(spec.vr(var).expect("a variable of the spec")).expect("in range");
    let unit = if v.unit.is_empty() || v.unit == "1" { String::new() } else { format!(" ({})", v.unit) };
    format!("{inst}.{var}{unit}: {}", v.description)
}

fn unique(what: &'static str, ports: &[Port]) -> Result<(), CodegenError> {
    for (j, p) in ports.iter().enumerate() {
        if let Some(q) = ports[..j].iter().find(|q| q.name == p.name) {
            return Err(CodegenError::BadName {
                what,
                name: p.doc.split(':').next().unwrap_or_default().to_string(),
                why: format!(
                    "gives the field name '{}', as '{}' does",
                    p.name,
                    q.doc.split(':').next().unwrap_or_default()
                ),
            });
        }
    }
    Ok(())
}

/// The whole system: unconnected inputs in, the recording (or every output) out.
fn ports_system(
    desc: &SystemDesc,
    units: &mut [Unit],
    sys: &torsion_master::System,
) -> Result<(Vec<Port>, Vec<Port>), CodegenError> {
    let split = |p: &str| {
        let (i, v) = p.split_once('.').expect("checked by the master");
        (i.to_string(), v.to_string())
    };
    let id_of = |units: &[Unit], inst: &str| units.iter().find(|u| u.inst == inst).expect("a unit").id.clone();
    // connections: input -> output local; the output is read
    let mut fed: Vec<((String, String), String, String)> = Vec::new();
    for c in &desc.connections {
        let (si, sv) = split(&c.from);
        let (di, dv) = split(&c.to);
        let sid = id_of(units, &si);
        unit_of(units, &si).reads.insert(sv.clone());
        fed.push(((di, dv), local(&sid, &sv), si));
    }
    let mut ins = Vec::new();
    for u in units.iter_mut() {
        let spec = sys.instance(&u.inst).expect("built").spec();
        let values = sys.instance(&u.inst).expect("built").values();
        for var in names_of(spec, Causality::Input) {
            let (expr, src) = match fed.iter().find(|((i, v), _, _)| *i == u.inst && *v == var) {
                Some((_, e, s)) => (e.clone(), Some(s.clone())),
                None => {
                    let name = format!("{}_{}", u.id, ident_part(&var));
                    ins.push(Port {
                        name: name.clone(),
                        start: get(spec, values, &var),
                        source: format!("{}.{var}", u.inst),
                        doc: doc_of(spec, &var, &u.inst),
                    });
                    (format!("i.{name}"), None)
                }
            };
            u.inputs.push((var, expr, src));
        }
    }
    let recorded: Vec<(String, String)> = if desc.recording.vars.is_empty() {
        units
            .iter()
            .flat_map(|u| {
                let spec = sys.instance(&u.inst).expect("built").spec();
                names_of(spec, Causality::Output)
                    .into_iter()
                    .map(|v| (format!("{}.{v}", u.inst), format!("{}_{v}", u.id)))
            })
            .collect()
    } else {
        desc.recording.vars.iter().map(|r| (r.path.clone(), r.alias.clone())).collect()
    };
    let mut outs = Vec::new();
    for (path, alias) in recorded {
        let (inst, var) = split(&path);
        let spec = sys.instance(&inst).expect("built").spec();
        let vspec = spec.var(spec.vr(&var).expect("checked")).expect("in range");
        let u = unit_of(units, &inst);
        let expr = match vspec.causality {
            Causality::Output => {
                u.reads.insert(var.clone());
                local(&u.id, &var)
            }
            Causality::Input => u.inputs.iter().find(|(v, _, _)| *v == var).expect("every input").1.clone(),
            Causality::Local if var == "i_term" && matches!(u.law, Law::Controller { .. }) => {
                u.reads.insert(var.clone());
                local(&u.id, &var)
            }
            _ => {
                // parameters and the other locals are constant without scripted changes
                let name = format!("{}_{}", u.id, ident_part(&var));
                if !u.params.iter().any(|f| f.name == name) {
                    let x = get(spec, sys.instance(&inst).expect("built").values(), &var);
                    u.params.push(Field::scalar(name.clone(), x, format!("{path} (recorded, constant)")));
                    u.consts.push(var.clone());
                }
                format!("p.{name}")
            }
        };
        outs.push(Port { name: ident(&alias), start: 0.0, source: expr, doc: doc_of(spec, &var, &inst) });
    }
    unique("input", &ins)?;
    unique("recorded variable", &outs)?;
    let mut all: Vec<&str> = Vec::new();
    for u in units.iter() {
        for f in u.params.iter().chain(&u.vars) {
            if all.contains(&f.name.as_str()) {
                return Err(CodegenError::BadName {
                    what: "instance",
                    name: u.inst.clone(),
                    why: format!("gives the field name '{}' twice (instance names that differ only in characters other than letters, digits and _)", f.name),
                });
            }
            all.push(&f.name);
        }
    }
    Ok((ins, outs))
}
