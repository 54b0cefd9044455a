//! Linear N-mass chain (kind `NMassChain`): `n` inertias joined in series by
//! `n − 1` compliant, damped shafts; motor torque on mass 1, load torque on mass n.
//!
//! # Equations (001 eqs. 6–7: one resonance mode per shaft)
//!
//! ```text
//! s_i  = K_i (φ_i − φ_{i+1}) + b_i (ω_i − ω_{i+1})          shaft i = 1..n−1  [N.m]
//! J_1 ω̇_1 = τm − s_1 − bm ω_1
//! J_i ω̇_i = s_{i−1} − s_i                                   i = 2..n−1
//! J_n ω̇_n = s_{n−1} − bl ω_n + τl
//! φ̇_i = ω_i
//! ```
//!
//! For `n = 2` this is [`super::two_mass::TwoMass`] (`J1 = Jm`, `J2 = Jl`,
//! `K1 = Ks`, `b1 = b`). Signs and units as there: SI, common positive direction,
//! a torque input is positive when it accelerates its mass; `tau_s<i>` is
//! positive when mass i leads mass i+1 and decelerates mass i.
//!
//! The locals are the undamped modal frequencies (all `b_i`, `bm`, `bl` ignored):
//! `w_r1 < … < w_r(n−1)` are the square roots of the non-zero eigenvalues of
//! `M⁻¹K` (the poles `ω_i` of 001 eq. 6; the zero eigenvalue is the rigid-body
//! mode), and `w_a1 < … < w_a(n−1)` those of the chain with mass 1 clamped (the
//! zeros `ω_zi` of 001 eq. 6, the antiresonances of the motor-speed response).
//! `M = diag(J)`, `K` the stiffness matrix of the shafts; computed in `configure`
//! as the eigenvalues of the symmetric tridiagonal `M^{-1/2} K M^{-1/2}` by
//! Sturm-count bisection (tests: closed forms of uniform chains, the hand-expanded
//! three-mass characteristic polynomial).
//!
//! # State and discretization
//! `x = [φ_1, θ_1, …, θ_{n−1}, ω_1, …, ω_n]` with the shaft twists
//! `θ_i = φ_i − φ_{i+1}`; the angles are `φ_{i+1} = φ_i − θ_i`. No direct
//! feedthrough. Exact zero-order hold by the augmented matrix exponential
//! ([`crate::lti::Method::Zoh`]), cached per step size (module `plant::zoh`); the
//! step is a `2n × 2n` matrix-vector product into preallocated storage; it and the outputs are
//! the kernel `torsion_kernels::chain` (on slices, so generated code can pass fixed arrays).
//!
//! # Variables (structural argument `n`, 2..=16, default 3)
//! Parameters (fixed): `J1..Jn` (> 0, kg.m2), `K1..K(n−1)` (> 0, N.m/rad),
//! `b1..b(n−1)` (≥ 0, N.m.s/rad), `bm`, `bl` (≥ 0, N.m.s/rad, viscous friction
//! on mass 1 and mass n), initial values `phi1_0..phin_0` (rad), `w1_0..wn_0`
//! (rad/s). Inputs `tau_m`, `tau_l` (N.m). Outputs `w1..wn` (rad/s), `phi1..phin`
//! (rad), `tau_s1..tau_s(n−1)` (N.m). Locals `w_r1..w_r(n−1)`, `w_a1..w_a(n−1)`
//! (rad/s). Value references: see [`ChainLayout`].

use super::zoh::ZohCache;
use crate::lti::StateSpace;
use crate::registry::{num_arg, Args};
use nalgebra::DMatrix;
use torsion_core::{restore_into, Block, BlockError, BlockSpec, VarSpec};

/// Smallest number of masses.
pub const N_MIN: usize = 2;
/// Largest number of masses.
pub const N_MAX: usize = 16;

/// Value references of an `n`-mass chain (all indices 0-based: mass `i` in `0..n`,
/// shaft `i` in `0..n−1` joins masses `i` and `i+1`; the names are 1-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChainLayout {
    /// Number of masses `n`.
    pub n: usize,
}

impl ChainLayout {
    /// Value reference of parameter `J<i+1>`: inertia of mass `i` (kg·m², > 0).
    pub fn j(&self, i: usize) -> usize {
        i
    }
    /// Value reference of parameter `K<i+1>`: stiffness of shaft `i` (N·m/rad, > 0).
    pub fn k(&self, i: usize) -> usize {
        self.n + i
    }
    /// Value reference of parameter `b<i+1>`: internal damping of shaft `i` (N·m·s/rad, ≥ 0).
    pub fn b(&self, i: usize) -> usize {
        2 * self.n - 1 + i
    }
    /// Value reference of parameter `bm`: viscous friction on the first mass (N·m·s/rad, ≥ 0).
    pub fn bm(&self) -> usize {
        3 * self.n - 2
    }
    /// Value reference of parameter `bl`: viscous friction on the last mass (N·m·s/rad, ≥ 0).
    pub fn bl(&self) -> usize {
        3 * self.n - 1
    }
    /// Value reference of parameter `phi<i+1>_0`: angle of mass `i` at `t0` (rad).
    pub fn phi0(&self, i: usize) -> usize {
        3 * self.n + i
    }
    /// Value reference of parameter `w<i+1>_0`: speed of mass `i` at `t0` (rad/s).
    pub fn w0(&self, i: usize) -> usize {
        4 * self.n + i
    }
    /// Value reference of input `tau_m`: motor torque on the first mass (N·m, positive accelerates it).
    pub fn tau_m(&self) -> usize {
        5 * self.n
    }
    /// Value reference of input `tau_l`: load torque on the last mass (N·m, positive accelerates it).
    pub fn tau_l(&self) -> usize {
        5 * self.n + 1
    }
    /// Value reference of output `w<i+1>`: speed of mass `i` (rad/s).
    pub fn w(&self, i: usize) -> usize {
        5 * self.n + 2 + i
    }
    /// Value reference of output `phi<i+1>`: angle of mass `i` (rad).
    pub fn phi(&self, i: usize) -> usize {
        6 * self.n + 2 + i
    }
    /// Value reference of output `tau_s<i+1>`: torque of shaft `i`, `K (φ_i − φ_{i+1}) + b (ω_i − ω_{i+1})`
    /// (N·m, positive when mass `i` leads mass `i+1`).
    pub fn tau_s(&self, i: usize) -> usize {
        7 * self.n + 2 + i
    }
    /// Value reference of local `w_r<i+1>`: undamped resonance `i` (rad/s, ascending in `i`).
    pub fn w_r(&self, i: usize) -> usize {
        8 * self.n + 1 + i
    }
    /// Value reference of local `w_a<i+1>`: undamped antiresonance `i`, first mass clamped (rad/s, ascending in `i`).
    pub fn w_a(&self, i: usize) -> usize {
        9 * self.n + i
    }
    /// Number of variables.
    pub fn len(&self) -> usize {
        10 * self.n - 1
    }
    /// Always `false`: a chain has at least `N_MIN` masses.
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// Linear chain of `n` inertias with ZOH-exact discretization.
#[derive(Debug, Clone)]
pub struct NMassChain {
    spec: BlockSpec,
    lay: ChainLayout,
    zoh: ZohCache,
    /// `Φ` (`2n × 2n`) and `Γ` (`2n × 2`) for the cached step, row-major.
    ad: Vec<f64>,
    bd: Vec<f64>,
    /// `[φ_1, θ_1..θ_{n−1}, ω_1..ω_n]`.
    x: Vec<f64>,
    scratch: Vec<f64>,
    k: Vec<f64>,
    b: Vec<f64>,
    w_r: Vec<f64>,
    w_a: Vec<f64>,
}

fn spec_for(n: usize) -> BlockSpec {
    let mut vars = Vec::with_capacity(10 * n - 1);
    for i in 1..=n {
        vars.push(
            VarSpec::param(format!("J{i}"), "kg.m2", 1e-3).positive().describe_owned(format!("inertia of mass {i}")),
        );
    }
    for i in 1..n {
        vars.push(
            VarSpec::param(format!("K{i}"), "N.m/rad", 1.0)
                .positive()
                .describe_owned(format!("stiffness of shaft {i} (mass {i} to mass {})", i + 1)),
        );
    }
    for i in 1..n {
        vars.push(
            VarSpec::param(format!("b{i}"), "N.m.s/rad", 0.0)
                .non_negative()
                .describe_owned(format!("internal damping of shaft {i}")),
        );
    }
    vars.push(VarSpec::param("bm", "N.m.s/rad", 0.0).non_negative().describe("viscous friction on mass 1"));
    vars.push(VarSpec::param("bl", "N.m.s/rad", 0.0).non_negative().describe("viscous friction on mass n"));
    for i in 1..=n {
        vars.push(VarSpec::param(format!("phi{i}_0"), "rad", 0.0).describe_owned(format!("initial angle of mass {i}")));
    }
    for i in 1..=n {
        vars.push(VarSpec::param(format!("w{i}_0"), "rad/s", 0.0).describe_owned(format!("initial speed of mass {i}")));
    }
    vars.push(VarSpec::input("tau_m", "N.m", 0.0).describe("motor torque on mass 1, positive accelerates it"));
    vars.push(VarSpec::input("tau_l", "N.m", 0.0).describe("load torque on mass n, positive accelerates it"));
    for i in 1..=n {
        vars.push(VarSpec::output(format!("w{i}"), "rad/s").describe_owned(format!("speed of mass {i}")));
    }
    for i in 1..=n {
        vars.push(VarSpec::output(format!("phi{i}"), "rad").describe_owned(format!("angle of mass {i}")));
    }
    for i in 1..n {
        vars.push(
            VarSpec::output(format!("tau_s{i}"), "N.m")
                .describe_owned(format!("torque of shaft {i}: K{i} (phi{i} - phi{j}) + b{i} (w{i} - w{j})", j = i + 1)),
        );
    }
    for i in 1..n {
        vars.push(VarSpec::local(format!("w_r{i}"), "rad/s").describe_owned(format!("undamped resonance {i}")));
    }
    for i in 1..n {
        vars.push(
            VarSpec::local(format!("w_a{i}"), "rad/s")
                .describe_owned(format!("undamped antiresonance {i} (mass 1 clamped)")),
        );
    }
    BlockSpec::new("NMassChain", "linear chain of n inertias joined by n-1 damped shafts (ZOH exact)", vars)
}

/// Square roots of the eigenvalues of `S = M^{-1/2} K M^{-1/2}`, ascending, for the
/// tridiagonal stiffness matrix `K` of a chain (`S` is symmetric tridiagonal:
/// `S_ii = K_ii/J_i`, `S_i,i+1 = K_i,i+1/√(J_i J_i+1)`).
///
/// Each eigenvalue is found by bisection on the Sturm count: the number of eigenvalues
/// of `S` below `x` is the number of negative pivots `d_1 = S_11 − x`,
/// `d_i = (S_ii − x) − S_i−1,i² / d_i−1` (LDLᵀ of `S − xI`), inside the Gershgorin
/// interval, halved until the midpoint is one of its ends (the last bit; at most 4096
/// halvings; a non-finite interval gives NaN, which the instance refuses). No iterative
/// eigen decomposition is used (see the design crate's `roots` module for why).
fn modal_frequencies(k: DMatrix<f64>, j: &[f64]) -> Vec<f64> {
    const BISECTION_MAX_HALVINGS: usize = 4096;
    let n = j.len();
    let diag: Vec<f64> = (0..n).map(|i| k[(i, i)] / j[i]).collect();
    let off2: Vec<f64> = (1..n).map(|i| k[(i - 1, i)] * k[(i - 1, i)] / (j[i - 1] * j[i])).collect();
    // eigenvalues of S below x
    let count = |x: f64| {
        let mut below = 0;
        let mut d = 1.0;
        for i in 0..n {
            d = diag[i] - x - if i > 0 { off2[i - 1] / d } else { 0.0 };
            if d == 0.0 {
                d = -f64::EPSILON * (diag[i].abs() + x.abs()).max(f64::MIN_POSITIVE);
            }
            below += usize::from(d < 0.0);
        }
        below
    };
    let off = |i: usize| off2.get(i).map_or(0.0, |b| b.sqrt());
    let r = |i: usize| off(i) + if i > 0 { off(i - 1) } else { 0.0 };
    let lo0 = (0..n).map(|i| diag[i] - r(i)).fold(f64::INFINITY, f64::min);
    let hi0 = (0..n).map(|i| diag[i] + r(i)).fold(f64::NEG_INFINITY, f64::max);
    if !(lo0.is_finite() && hi0.is_finite() && diag.iter().chain(&off2).all(|x| x.is_finite())) {
        // Parameters whose K/J overflows: NaN frequencies, refused by the instance by name.
        return vec![f64::NAN; n];
    }
    (0..n)
        .map(|m| {
            // the (m+1)-th smallest eigenvalue: count(lo) <= m < count(hi)
            let (mut lo, mut hi) = (lo0 - 1e-300, hi0 + hi0.abs() * f64::EPSILON + 1e-300);
            // A finite interval of f64 shrinks to two neighbours in at most ~2100 halvings.
            for _ in 0..BISECTION_MAX_HALVINGS {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if count(mid) > m {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            (0.5 * (lo + hi)).max(0.0).sqrt()
        })
        .collect()
}

impl NMassChain {
    /// A chain of `n` masses; `n` must be in `2..=16`.
    pub fn new(n: usize) -> Result<Self, BlockError> {
        if !(N_MIN..=N_MAX).contains(&n) {
            return Err(BlockError::out_of_range("n", n as f64, format!("integer in [{N_MIN}, {N_MAX}]")));
        }
        Ok(NMassChain {
            spec: spec_for(n),
            lay: ChainLayout { n },
            zoh: ZohCache::new(),
            ad: vec![0.0; 4 * n * n],
            bd: vec![0.0; 4 * n],
            x: vec![0.0; 2 * n],
            scratch: vec![0.0; 2 * n],
            k: vec![0.0; n - 1],
            b: vec![0.0; n - 1],
            w_r: vec![0.0; n - 1],
            w_a: vec![0.0; n - 1],
        })
    }

    /// Constructor for the registry: structural argument `n` (default 3).
    pub fn from_args(args: &Args) -> Result<Box<dyn Block>, BlockError> {
        let n = num_arg(args, "n", 3.0)?;
        if !(n.fract() == 0.0 && (N_MIN as f64..=N_MAX as f64).contains(&n)) {
            return Err(BlockError::out_of_range("n", n, format!("integer in [{N_MIN}, {N_MAX}]")));
        }
        Ok(Box::new(Self::new(n as usize)?))
    }

    /// The value references of this chain.
    pub fn layout(&self) -> ChainLayout {
        self.lay
    }

    /// The continuous model `ẋ = A x + B [τm, τl]` in the state `[φ_1, θ.., ω..]`.
    pub fn state_space(j: &[f64], k: &[f64], b: &[f64], bm: f64, bl: f64) -> StateSpace {
        let n = j.len();
        let (th, om) = (|i: usize| 1 + i, |i: usize| n + i);
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        a[(0, om(0))] = 1.0;
        for i in 0..n - 1 {
            a[(th(i), om(i))] = 1.0;
            a[(th(i), om(i + 1))] = -1.0;
            // s_i = K_i θ_i + b_i (ω_i − ω_{i+1}) leaves mass i and enters mass i+1
            for (row, sign) in [(i, -1.0), (i + 1, 1.0)] {
                let r = om(row);
                a[(r, th(i))] += sign * k[i] / j[row];
                a[(r, om(i))] += sign * b[i] / j[row];
                a[(r, om(i + 1))] -= sign * b[i] / j[row];
            }
        }
        a[(om(0), om(0))] -= bm / j[0];
        a[(om(n - 1), om(n - 1))] -= bl / j[n - 1];
        let mut bb = DMatrix::zeros(2 * n, 2);
        bb[(om(0), 0)] = 1.0 / j[0];
        bb[(om(n - 1), 1)] = 1.0 / j[n - 1];
        StateSpace { a, b: bb, c: DMatrix::identity(2 * n, 2 * n), d: DMatrix::zeros(2 * n, 2) }
    }

    /// Undamped resonances (`n − 1`, ascending) and antiresonances (mass 1 clamped).
    pub fn undamped_modes(j: &[f64], k: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = j.len();
        let mut kk = DMatrix::zeros(n, n);
        for (i, &ki) in k.iter().enumerate() {
            kk[(i, i)] += ki;
            kk[(i + 1, i + 1)] += ki;
            kk[(i, i + 1)] -= ki;
            kk[(i + 1, i)] -= ki;
        }
        let clamped = kk.view((1, 1), (n - 1, n - 1)).into_owned();
        let mut wr = modal_frequencies(kk, j);
        wr.remove(0); // the rigid-body mode (eigenvalue 0)
        (wr, modal_frequencies(clamped, &j[1..]))
    }

    /// The kernel's outputs into the contiguous rows `w1..wn`, `phi1..phin`, `tau_s1..`.
    fn write_outputs(&self, v: &mut [f64]) {
        let (n, l) = (self.lay.n, self.lay);
        let (w, rest) = v[l.w(0)..l.tau_s(0) + n - 1].split_at_mut(n);
        let (phi, tau_s) = rest.split_at_mut(n);
        torsion_kernels::chain::output(&self.k, &self.b, &self.x, w, phi, tau_s);
    }
}

impl Block for NMassChain {
    fn spec(&self) -> &BlockSpec {
        &self.spec
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        let (n, l) = (self.lay.n, self.lay);
        let j: Vec<f64> = (0..n).map(|i| v[l.j(i)]).collect();
        self.k = (0..n - 1).map(|i| v[l.k(i)]).collect();
        self.b = (0..n - 1).map(|i| v[l.b(i)]).collect();
        let (wr, wa) = Self::undamped_modes(&j, &self.k);
        self.w_r = wr;
        self.w_a = wa;
        self.zoh.set_model(Self::state_space(&j, &self.k, &self.b, v[l.bm()], v[l.bl()]));
        Ok(())
    }
    fn initialize(&mut self, _t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        let (n, l) = (self.lay.n, self.lay);
        self.x[0] = v[l.phi0(0)];
        for i in 0..n - 1 {
            self.x[1 + i] = v[l.phi0(i)] - v[l.phi0(i + 1)];
            v[l.w_r(i)] = self.w_r[i];
            v[l.w_a(i)] = self.w_a[i];
        }
        for i in 0..n {
            self.x[n + i] = v[l.w0(i)];
        }
        self.write_outputs(v);
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.zoh.ensure_slices(h, &mut self.ad, &mut self.bd)?;
        let (tau_m, tau_l) = (v[self.lay.tau_m()], v[self.lay.tau_l()]);
        torsion_kernels::chain::step(&self.ad, &self.bd, &mut self.x, tau_m, tau_l, &mut self.scratch);
        self.write_outputs(v);
        Ok(())
    }
    fn state(&mut self, out: &mut Vec<f64>) -> Result<(), BlockError> {
        out.extend_from_slice(&self.x);
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        restore_into(&mut self.x, s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::two_mass::{tests::plant as two_mass, TwoMass};
    use crate::registry::{create, Arg};
    use torsion_core::Instance;

    fn chain(n: usize, params: &[(&str, f64)]) -> Instance {
        let mut args = Args::new();
        args.insert("n".into(), Arg::Num(n as f64));
        let mut c = Instance::new("chain", create("NMassChain", &args).unwrap());
        for (name, x) in params {
            c.set(name, *x).unwrap();
        }
        c
    }

    #[test]
    fn specs_are_valid_and_the_layout_matches_the_names() {
        for n in [2, 3, 7, 16] {
            let c = NMassChain::new(n).unwrap();
            let (s, l) = (c.spec(), c.layout());
            assert_eq!(s.validate(), Ok(()));
            assert_eq!(s.vars.len(), l.len());
            assert!(!s.has_feedthrough());
            let names = [
                ("J1", l.j(0)),
                (&format!("J{n}"), l.j(n - 1)),
                ("K1", l.k(0)),
                ("b1", l.b(0)),
                (&format!("b{}", n - 1), l.b(n - 2)),
                ("bm", l.bm()),
                ("bl", l.bl()),
                ("phi1_0", l.phi0(0)),
                (&format!("w{n}_0"), l.w0(n - 1)),
                ("tau_m", l.tau_m()),
                ("tau_l", l.tau_l()),
                ("w1", l.w(0)),
                (&format!("phi{n}"), l.phi(n - 1)),
                ("tau_s1", l.tau_s(0)),
                ("w_r1", l.w_r(0)),
                (&format!("w_a{}", n - 1), l.w_a(n - 2)),
            ];
            for (name, vr) in names {
                assert_eq!(s.vr(name), Some(vr as u32), "n = {n}: {name}");
            }
        }
    }

    #[test]
    fn the_structural_argument_is_checked() {
        for bad in [Arg::Num(1.0), Arg::Num(17.0), Arg::Num(2.5), Arg::Text("three".into())] {
            let mut args = Args::new();
            args.insert("n".into(), bad.clone());
            let e = create("NMassChain", &args).err().unwrap_or_else(|| panic!("{bad:?} accepted")).to_string();
            assert!(e.contains("'n'") || e.contains("n = "), "{e}");
        }
        let e = NMassChain::new(1).unwrap_err().to_string();
        assert!(e.contains("n = 1") && e.contains("[2, 16]"), "{e}");
        assert_eq!(create("NMassChain", &Args::new()).unwrap().spec().vars.len(), ChainLayout { n: 3 }.len());
    }

    #[test]
    fn two_mass_chain_equals_two_mass_plant() {
        let (jm, jl, ks, b, bm, bl) = (2.2e-3, 5.8e-3, 0.61, 1e-3, 3e-3, 2e-3);
        let mut p = two_mass(&[
            ("Jm", jm),
            ("Jl", jl),
            ("Ks", ks),
            ("b", b),
            ("bm", bm),
            ("bl", bl),
            ("phi_m0", 0.3),
            ("w_m0", 1.0),
            ("phi_l0", 0.1),
            ("w_l0", -2.0),
        ]);
        let mut c = chain(
            2,
            &[
                ("J1", jm),
                ("J2", jl),
                ("K1", ks),
                ("b1", b),
                ("bm", bm),
                ("bl", bl),
                ("phi1_0", 0.3),
                ("w1_0", 1.0),
                ("phi2_0", 0.1),
                ("w2_0", -2.0),
            ],
        );
        p.initialize(0.0).unwrap();
        c.initialize(0.0).unwrap();
        assert!((p.get("w_r").unwrap() - c.get("w_r1").unwrap()).abs() < 1e-12 * p.get("w_r").unwrap());
        assert!((p.get("w_a").unwrap() - c.get("w_a1").unwrap()).abs() < 1e-12 * p.get("w_a").unwrap());
        let pairs = [("w_m", "w1"), ("w_l", "w2"), ("phi_m", "phi1"), ("phi_l", "phi2"), ("tau_s", "tau_s1")];
        for k in 0..2000 {
            let (tm, tl) = ((k as f64 * 0.01).sin(), -0.2);
            p.set_real(&[TwoMass::TAU_M as u32, TwoMass::TAU_L as u32], &[tm, tl]).unwrap();
            c.set("tau_m", tm).unwrap();
            c.set("tau_l", tl).unwrap();
            p.step(1e-3).unwrap();
            c.step(1e-3).unwrap();
            for (a, b) in pairs {
                let (x, y) = (p.get(a).unwrap(), c.get(b).unwrap());
                assert!((x - y).abs() <= 1e-12 * (1.0 + x.abs()), "k = {k}: {a} = {x}, {b} = {y}");
            }
        }
    }

    /// Mode shape of the undamped 3-mass chain for eigenvalue λ = ω², from the rows
    /// of (K − λ M) φ = 0 solved by hand: φ1 = 1, φ2 = (K1 − λ J1)/K1,
    /// φ3 = K2 φ2/(K2 − λ J3).
    fn shape3(j: [f64; 3], k: [f64; 2], lam: f64) -> [f64; 3] {
        let p2 = (k[0] - lam * j[0]) / k[0];
        [1.0, p2, k[1] * p2 / (k[1] - lam * j[2])]
    }

    /// Free response from a modal initial condition: φ_i(t) = a·shape_i·cos ω t.
    fn check_mode(j: [f64; 3], k: [f64; 2], w: f64, sh: [f64; 3], a: f64) {
        let mut c = chain(3, &[("J1", j[0]), ("J2", j[1]), ("J3", j[2]), ("K1", k[0]), ("K2", k[1])]);
        for (i, shi) in sh.iter().enumerate() {
            c.set(&format!("phi{}_0", i + 1), a * shi).unwrap();
        }
        c.initialize(0.0).unwrap();
        let mut worst: f64 = 0.0;
        for s in 1..=2000 {
            c.step(1e-3).unwrap();
            let t = s as f64 * 1e-3;
            for (i, shi) in sh.iter().enumerate() {
                let want = a * shi * (w * t).cos();
                worst = worst.max((c.get(&format!("phi{}", i + 1)).unwrap() - want).abs());
                let want_w = -a * shi * w * (w * t).sin();
                worst = worst.max((c.get(&format!("w{}", i + 1)).unwrap() - want_w).abs() / w);
            }
        }
        assert!(worst < 1e-12, "mode at {w} rad/s: max |error| {worst:e}");
    }

    #[test]
    fn symmetric_three_mass_chain_oscillates_at_hand_derived_frequencies() {
        // J1 = J3 = Ja, J2 = Jb, K1 = K2 = K. Antisymmetric mode (a, 0, −a): ω² = K/Ja.
        // Symmetric mode (a, −2 Ja a/Jb, a): ω² = K/Ja + 2K/Jb (mass 1: Ja ω² = K (1 + 2Ja/Jb)).
        let (ja, jb, k): (f64, f64, f64) = (1e-3, 4e-3, 2.0);
        let w1 = (k / ja).sqrt();
        let w2 = (k / ja + 2.0 * k / jb).sqrt();
        let mut c = chain(3, &[("J1", ja), ("J2", jb), ("J3", ja), ("K1", k), ("K2", k)]);
        c.initialize(0.0).unwrap();
        assert!((c.get("w_r1").unwrap() - w1).abs() < 1e-10 * w1);
        assert!((c.get("w_r2").unwrap() - w2).abs() < 1e-10 * w2);
        let sh = shape3([ja, jb, ja], [k, k], w2 * w2);
        assert!((sh[1] + 2.0 * ja / jb).abs() < 1e-12 && (sh[2] - 1.0).abs() < 1e-12, "{sh:?}");
        // (shape3 is 0/0 for the antisymmetric mode, whose shape is given directly)
        check_mode([ja, jb, ja], [k, k], w1, [1.0, 0.0, -1.0], 1e-2);
        check_mode([ja, jb, ja], [k, k], w2, sh, 1e-2);
    }

    #[test]
    fn general_three_mass_resonances_are_the_roots_of_the_characteristic_polynomial() {
        // det(K − λM) = −λ [J1J2J3 λ² − (K1 J3 (J1+J2) + K2 J1 (J2+J3)) λ + K1K2 (J1+J2+J3)]
        // (expanded by hand); with mass 1 clamped: J2J3 λ² − (J2 K2 + J3 (K1+K2)) λ + K1K2.
        let (j, k) = ([2e-3, 1e-3, 5e-3], [3.0, 0.8]);
        let quad = |a: f64, b: f64, c: f64| {
            let d = (b * b - 4.0 * a * c).sqrt();
            [((b - d) / (2.0 * a)).sqrt(), ((b + d) / (2.0 * a)).sqrt()]
        };
        let wr = quad(
            j[0] * j[1] * j[2],
            k[0] * j[2] * (j[0] + j[1]) + k[1] * j[0] * (j[1] + j[2]),
            k[0] * k[1] * (j[0] + j[1] + j[2]),
        );
        let wa = quad(j[1] * j[2], j[1] * k[1] + j[2] * (k[0] + k[1]), k[0] * k[1]);
        let mut c = chain(3, &[("J1", j[0]), ("J2", j[1]), ("J3", j[2]), ("K1", k[0]), ("K2", k[1])]);
        c.initialize(0.0).unwrap();
        for i in 0..2 {
            let (r, a) = (c.get(&format!("w_r{}", i + 1)).unwrap(), c.get(&format!("w_a{}", i + 1)).unwrap());
            assert!((r - wr[i]).abs() < 1e-10 * wr[i], "w_r{}: {r} vs {}", i + 1, wr[i]);
            assert!((a - wa[i]).abs() < 1e-10 * wa[i], "w_a{}: {a} vs {}", i + 1, wa[i]);
        }
        // interlacing of poles and zeros (001 eq. 6 alternates resonances and antiresonances)
        assert!(wa[0] < wr[0] && wr[0] < wa[1] && wa[1] < wr[1]);
        // the simulated free motion follows each hand-derived mode exactly
        check_mode(j, k, wr[0], shape3(j, k, wr[0] * wr[0]), 5e-3);
        check_mode(j, k, wr[1], shape3(j, k, wr[1] * wr[1]), 5e-3);
    }

    #[test]
    fn uniform_chains_have_the_closed_form_modes() {
        // n equal masses J, equal shafts K: free–free λ_k = 4K/J sin²(kπ/2n), k = 0..n−1
        // (k = 0 the rigid mode); mass 1 clamped leaves m = n − 1 masses tied to ground by
        // the first shaft: λ_k = 4K/J sin²((2k−1)π/(2(2m+1))), k = 1..m.
        let (jj, kk) = (2e-3, 3.5);
        for n in [2usize, 5, 16] {
            let m = n - 1;
            let (wr, wa) = NMassChain::undamped_modes(&vec![jj; n], &vec![kk; m]);
            let w0 = 2.0 * (kk / jj).sqrt();
            for k in 1..n {
                let want = w0 * (k as f64 * std::f64::consts::PI / (2 * n) as f64).sin();
                assert!((wr[k - 1] - want).abs() <= 1e-12 * want, "n = {n}, w_r{k}: {} vs {want}", wr[k - 1]);
                let want = w0 * ((2 * k - 1) as f64 * std::f64::consts::PI / (2 * (2 * m + 1)) as f64).sin();
                assert!((wa[k - 1] - want).abs() <= 1e-12 * want, "n = {n}, w_a{k}: {} vs {want}", wa[k - 1]);
            }
        }
    }

    #[test]
    fn momentum_balance_and_shaft_torques_hold_for_a_long_chain() {
        // Σ J_i ω̇_i = τm + τl (inner shaft torques cancel); without friction
        // Σ J_i ω_i = (τm + τl) t exactly.
        let n = 6;
        let mut c = chain(n, &[("tau_m", 0.4), ("tau_l", -0.1)]);
        let j: Vec<f64> = (0..n).map(|i| 1e-3 * (1.0 + i as f64)).collect();
        for (i, ji) in j.iter().enumerate() {
            c.set(&format!("J{}", i + 1), *ji).unwrap();
        }
        for i in 0..n - 1 {
            c.set(&format!("K{}", i + 1), 1.0 + i as f64).unwrap();
            c.set(&format!("b{}", i + 1), 1e-3).unwrap();
        }
        c.initialize(0.0).unwrap();
        for s in 1..=500 {
            c.step(1e-3).unwrap();
            let t = s as f64 * 1e-3;
            let mom: f64 = (0..n).map(|i| j[i] * c.get(&format!("w{}", i + 1)).unwrap()).sum();
            assert!((mom - 0.3 * t).abs() < 1e-13, "t = {t}: {mom}");
        }
        for i in 1..n {
            let (pa, pb) = (c.get(&format!("phi{i}")).unwrap(), c.get(&format!("phi{}", i + 1)).unwrap());
            let (wa, wb) = (c.get(&format!("w{i}")).unwrap(), c.get(&format!("w{}", i + 1)).unwrap());
            let want = i as f64 * (pa - pb) + 1e-3 * (wa - wb);
            assert!((c.get(&format!("tau_s{i}")).unwrap() - want).abs() < 1e-12);
        }
        let snap = c.snapshot().unwrap();
        assert_eq!(snap.internal.len(), 2 * n);
    }

    /// Found by the extreme-parameter property (components/blocks/tests/prop_parameters.rs):
    /// `K/J` overflowing to inf made the Sturm bisection's midpoint NaN, and it never ended.
    /// The frequencies are now NaN and the instance refuses them by name, at once.
    #[test]
    fn overflowing_stiffness_over_inertia_is_refused_by_name_not_a_hang() {
        let mut c = chain(3, &[("J1", 1e-300), ("K1", 1e300), ("K2", 1e300)]);
        let e = c.initialize(0.0).unwrap_err().to_string();
        assert!(e.contains("'chain'") && e.contains("w_r1") && e.contains("NaN"), "{e}");
    }
}
