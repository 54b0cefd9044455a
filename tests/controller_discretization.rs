//! Which discretization keeps the bench's m-IPD loop stable at `Ts = 1 ms` (000 Sec. III-C, IV).
//!
//! Plant: the bench case `(m, n) = (2, 0)`, 4 mm shaft (`q ≈ 0.7964`, `ωa ≈ 24.43 rad/s`), held by the
//! zero-order hold (the `TwoMass` block's own discretization, exact for a held torque). Controller: the
//! `MIPD` block with the m-IPD design `γ1 = 2.5, γ2 = γ3 = γ4 = 2` (000 eqs. 43–46) denormalized by
//! 000 eqs. 7–10, discretized by each method. The sampled loop (Gauss–Seidel: `u[k]` from `ωm(t_k)`) is
//!
//! ```text
//! xp[k+1] = Φ xp[k] + Γ u[k],  xc[k+1] = Ad xc[k] + Bd_y ωm[k],  u[k] = Cd xc[k] + Dd_y ωm[k],  ωm = xp[1]
//! ```
//!
//! with `xp = [θ, ωm, ωl]` (the rigid-body angle does not feed back). Stability is decided three ways that
//! must agree: the Schur–Cohn test of `det(zI − A_cl)` (Faddeev–LeVerrier), the spectral radius by
//! repeated squaring, and the growth rate of a simulation of the actual blocks in the master.
//! Results are documented in `docs/blocks/control.md` ("Discretization and stability").

mod controller_support;

use controller_support::*;
use torsion_blocks::control::{Ipd, Mats};
use torsion_blocks::lti::Method;
use torsion_blocks::{create, Args};
use torsion_core::{Block, Instance};
use torsion_master::{Recorder, SystemBuilder};

const TS: f64 = 1e-3;

/// Physical m-IPD gains `[Kp, Ki, Kd, Td]` for a plant with `jm`, `ωa`, `q`.
fn mipd_physical(jm: f64, wa: f64, q: f64) -> [f64; 4] {
    denormalize(mipd_cra(q), jm, wa, q)
}

fn mipd_block_try(g: [f64; 4], ts: f64, method: Method) -> Result<Ipd, torsion_core::BlockError> {
    let mut b = Ipd::new(torsion_design::Controller::Mipd);
    let mut v = b.spec().start_values();
    v[Ipd::TS] = ts;
    v[Ipd::METHOD] = method.code() as f64;
    (v[Ipd::KP], v[Ipd::KI], v[Ipd::KD], v[Ipd::TD]) = (g[0], g[1], g[2], g[3]);
    b.configure(&v)?;
    Ok(b)
}

fn mipd_block(g: [f64; 4], ts: f64, method: Method) -> Ipd {
    mipd_block_try(g, ts, method).unwrap_or_else(|e| panic!("{method:?}: {e}"))
}

/// Closed-loop matrix of the sampled loop, state `[θ, ωm, ωl, xc0, xc1]`.
fn sampled_loop(jm: f64, jl: f64, ks: f64, m: &Mats, ts: f64) -> Mat {
    let (a, b) = speed_plant(jm, jl, ks);
    let (phi, gam) = zoh(&a, &b, ts);
    let mut acl = zeros(5, 5);
    for i in 0..3 {
        for j in 0..3 {
            acl[i][j] = phi[i][j];
        }
        acl[i][1] += gam[i] * m.dd[1];
        for j in 0..2 {
            acl[i][3 + j] = gam[i] * m.cd[j];
        }
    }
    for i in 0..2 {
        acl[3 + i][1] = m.bd[i][1];
        for j in 0..2 {
            acl[3 + i][3 + j] = m.ad[i][j];
        }
    }
    acl
}

struct Verdict {
    method: Method,
    rho: f64,
    schur: Result<(), String>,
}

/// The verdict of every method the block accepts at `ts` (it refuses one whose own pole leaves the unit circle).
fn verdicts(jm: f64, jl: f64, ks: f64, g: [f64; 4], ts: f64) -> Vec<Verdict> {
    Method::ALL
        .iter()
        .filter_map(|&method| {
            let acl = sampled_loop(jm, jl, ks, mipd_block_try(g, ts, method).ok()?.mats(), ts);
            Some(Verdict { method, rho: spectral_radius(&acl), schur: schur_cohn(&charpoly(&acl)) })
        })
        .collect()
}

/// The first `Ts` (to 0.1 %) at which the sampled loop loses stability, scanning up from 10 µs in 1 % steps
/// (by the spectral radius: the Schur–Cohn test of the z-polynomial is ill-conditioned when all poles crowd
/// near `z = 1` at small `Ts`); `None` if stable up to 20 ms.
fn critical_ts(jm: f64, jl: f64, ks: f64, g: [f64; 4], method: Method) -> Option<f64> {
    // `None` where the block refuses the discretization (its own pole outside the unit circle,
    // e.g. forward Euler once Ts > 2 Td): the search stops there without a critical Ts.
    let stable = |ts: f64| -> Option<bool> {
        let b = mipd_block_try(g, ts, method).ok()?;
        Some(spectral_radius(&sampled_loop(jm, jl, ks, b.mats(), ts)) < 1.0)
    };
    let mut ts = 1e-5;
    while ts < 2e-2 {
        let next = ts * 1.01;
        match stable(next) {
            None => return None,
            Some(true) => {}
            Some(false) => {
                let (mut lo, mut hi) = (ts, next);
                while hi / lo > 1.001 {
                    let mid = 0.5 * (lo + hi);
                    if stable(mid) == Some(true) {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                return Some(lo);
            }
        }
        ts = next;
    }
    None
}

#[test]
fn support_routines_against_closed_forms() {
    // expm of a rotation generator is the rotation; ZOH of 1/s is (1, h).
    let w = 3.0;
    let e = expm(&vec![vec![0.0, w], vec![-w, 0.0]]);
    assert!((e[0][0] - w.cos()).abs() < 1e-14 && (e[0][1] - w.sin()).abs() < 1e-14, "{e:?}");
    let (phi, gam) = zoh(&vec![vec![0.0]], &[1.0], 0.25);
    assert!((phi[0][0] - 1.0).abs() < 1e-15 && (gam[0] - 0.25).abs() < 1e-15);
    // charpoly of a companion matrix; Schur–Cohn and ρ on polynomials with known roots.
    let p = [-(0.5 * -0.9 * 0.2), 0.5 * -0.9 + 0.5 * 0.2 + -0.9 * 0.2, -(0.5 - 0.9 + 0.2), 1.0];
    let comp = vec![vec![0.0, 1.0, 0.0], vec![0.0, 0.0, 1.0], vec![-p[0], -p[1], -p[2]]];
    let c = charpoly(&comp);
    assert!(c.iter().zip(&p).all(|(x, y)| (x - y).abs() < 1e-14), "{c:?}");
    assert!(schur_cohn(&c).is_ok());
    assert!((spectral_radius(&comp) - 0.9).abs() < 1e-9, "{}", spectral_radius(&comp));
    // z² + 0.5 z + 1.21: complex pair of modulus 1.1 → unstable at step 0; ρ = 1.1.
    assert!(schur_cohn(&[1.21, 0.5, 1.0]).unwrap_err().contains("step 0"));
    let comp = vec![vec![0.0, 1.0], vec![-1.21, -0.5]];
    assert!((spectral_radius(&comp) - 1.1).abs() < 1e-9);
    // z² − 0.2 z − 1.2 = (z − 1.2)(z + 1): |a0| = 1.2 > 1 fails at once; (z−0.5)(z+1.5) = z² + z − 0.75 fails
    // at step 1 (|a0| < |an| but the reduced polynomial has its root outside).
    assert!(schur_cohn(&[-0.75, 1.0, 1.0]).unwrap_err().contains("step 1"));
}

#[test]
fn mipd_design_at_q_07964_hits_the_ratio_targets_and_agrees_with_torsion_design() {
    let b = bench_q07964();
    assert!((b.q - 0.7964).abs() < 5e-5, "q = {}", b.q);
    let g = mipd_cra(b.q);
    let [kp, ki, kd, td] = g;
    let q = b.q;
    // 000 eqs. 43–46.
    let gam = [
        kp * kp / (ki * (1.0 + ki + kd)),
        (1.0 + ki + kd).powi(2) / (kp * (td + kp)),
        (td + kp).powi(2) / ((q + kd) * (1.0 + ki + kd)),
        (q + kd).powi(2) / (td * q * (td + kp)),
    ];
    for (got, want) in gam.iter().zip([2.5, 2.0, 2.0, 2.0]) {
        assert!((got - want).abs() < 1e-12, "γ = {gam:?}");
    }
    assert!(kp > 0.0 && ki > 0.0 && td > 0.0 && kd < 0.0, "admissible with Kd* < 0 (000 Fig. 10): {g:?}");
    let d = torsion_design::design_mipd(q).expect("torsion_design m-IPD design at q = 0.7964");
    for (x, y) in [(d.gains.kp, kp), (d.gains.ki, ki), (d.gains.kd, kd), (d.gains.td, td)] {
        assert!((x - y).abs() < 1e-9 * y.abs().max(1.0), "torsion_design {:?} vs closed form {g:?}", d.gains);
    }
    let p = d.gains.denormalize(b.jm, b.wa, b.q).unwrap();
    let mine = mipd_physical(b.jm, b.wa, b.q);
    assert!((p.td - mine[3]).abs() < 1e-12 && (p.kd - mine[2]).abs() < 1e-12);
    // Td = Td*/ωa with the motor-side referred bench: just under 1 ms. Below 0.5 ms needs ωa doubled, i.e.
    // Table II's Ks unreferred against referred inertias.
    assert!((p.td - td / b.wa).abs() < 1e-15);
    assert!(p.td > 0.9e-3 && p.td < 1.0e-3, "Td = {} s", p.td);
    assert!((td / (2.0 * b.wa) - 0.4866e-3).abs() < 1e-6, "Td with ωa doubled = {}", td / (2.0 * b.wa));
}

/// Polynomial helpers (ascending coefficients).
fn pmul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            c[i + j] += x * y;
        }
    }
    c
}
fn psub(a: &[f64], b: &[f64]) -> Vec<f64> {
    (0..a.len().max(b.len())).map(|i| a.get(i).unwrap_or(&0.0) - b.get(i).unwrap_or(&0.0)).collect()
}
fn peval(c: &[f64], z: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, x| acc * z + x)
}

/// `(N_k, D_k)` of the discrete controller `u = K(z) ωm` (r = 0) from the paper's law
/// `K(s) = −(Kd s² + Kp s + Ki)/(s (Td s + 1))` (000 Fig. 2(c)), by each method's own definition:
/// substitution `s = a(z)/b(z)` (Tustin `2(z−1)/(h(z+1))`, backward Euler `(z−1)/(z h)`, forward Euler
/// `(z−1)/h`), and for ZOH the step-invariant transform of the partial fractions
/// `K(s) = −Kd/Td − Ki/s + β/(Td s + 1)`, `β = Kd/Td − Kp + Ki Td`:
/// `K(z) = −Kd/Td − Ki h/(z − 1) + β (1 − p)/(z − p)`, `p = e^{−h/Td}`.
fn controller_tf(g: [f64; 4], h: f64, method: Method) -> (Vec<f64>, Vec<f64>) {
    let [kp, ki, kd, td] = g;
    let sub = |a: Vec<f64>, b: Vec<f64>| {
        let c = |p: &Vec<f64>, i: usize| p.get(i).copied().unwrap_or(0.0);
        let (aa, ab, bb) = (pmul(&a, &a), pmul(&a, &b), pmul(&b, &b));
        let num: Vec<f64> = (0..3).map(|i| -(kd * c(&aa, i) + kp * c(&ab, i) + ki * c(&bb, i))).collect();
        let den: Vec<f64> = (0..3).map(|i| td * c(&aa, i) + c(&ab, i)).collect();
        (num, den)
    };
    match method {
        Method::Tustin => sub(vec![-2.0, 2.0], vec![h, h]),
        Method::BackwardEuler => sub(vec![-1.0, 1.0], vec![0.0, h]),
        Method::ForwardEuler => sub(vec![-1.0, 1.0], vec![h]),
        Method::Zoh => {
            let p = (-h / td).exp();
            let beta = kd / td - kp + ki * td;
            let (z1, zp) = (vec![-1.0, 1.0], vec![-p, 1.0]);
            let den = pmul(&z1, &zp);
            let num = psub(&psub(&pmul(&[-kd / td], &den), &pmul(&[ki * h], &zp)), &pmul(&[-beta * (1.0 - p)], &z1));
            (num, den)
        }
    }
}

/// Monic closed-loop characteristic polynomial `D_p D_k − N_p N_k` (feedback `u = K ωm`), with the ZOH
/// plant's `D_p = det(zI − Φ)` and `N_p = det(zI − Φ + Γ C) − D_p` (`C` picks `ωm`).
fn loop_poly_from_tfs(jm: f64, jl: f64, ks: f64, g: [f64; 4], h: f64, method: Method) -> Vec<f64> {
    let (a, b) = speed_plant(jm, jl, ks);
    let (phi, gam) = zoh(&a, &b, h);
    let dp = charpoly(&phi);
    let mut pgc = phi.clone();
    for (i, row) in pgc.iter_mut().enumerate() {
        row[1] -= gam[i];
    }
    let np = psub(&charpoly(&pgc), &dp);
    let (nk, dk) = controller_tf(g, h, method);
    let c = psub(&pmul(&dp, &dk), &pmul(&np, &nk));
    let lead = *c.last().unwrap();
    c.iter().map(|x| x / lead).collect()
}

#[test]
fn sampled_mipd_loop_at_ts_1ms_stability_by_method() {
    let b = bench_q07964();
    let g = mipd_physical(b.jm, b.wa, b.q);
    // The bench; and ωa × 2 (Ks × 4, same inertias; design redone, Td halves).
    for (label, ks) in [("bench", b.ks), ("wa x 2", 4.0 * b.ks)] {
        let wa = (ks / b.jl).sqrt();
        let g = if label == "bench" { g } else { mipd_physical(b.jm, wa, b.q) };
        eprintln!("{label}: Kp = {:.6e}, Ki = {:.6e}, Kd = {:.6e}, Td = {:.6e} s", g[0], g[1], g[2], g[3]);
        // the block refuses exactly the discretizations whose own pole leaves the unit circle:
        // forward Euler maps the filter pole -1/Td to 1 - Ts/Td, outside once Ts > 2 Td
        for &m in Method::ALL.iter() {
            let refused = mipd_block_try(g, TS, m).is_err();
            assert_eq!(refused, m == Method::ForwardEuler && TS > 2.0 * g[3], "{label} {m:?}");
        }
        for v in verdicts(b.jm, b.jl, ks, g, TS) {
            let crit = critical_ts(b.jm, b.jl, ks, g, v.method);
            // The block's discrete matrices against the method's definition applied to the paper's law.
            let acl = sampled_loop(b.jm, b.jl, ks, mipd_block(g, TS, v.method).mats(), TS);
            let from_block = charpoly(&acl);
            let from_tfs = loop_poly_from_tfs(b.jm, b.jl, ks, g, TS, v.method);
            assert_eq!(from_tfs.len(), 6);
            for (i, (x, y)) in from_block.iter().zip(&from_tfs).enumerate() {
                assert!((x - y).abs() < 1e-9, "{label} {:?}: z^{i}: block {x}, TFs {y}", v.method);
            }
            // Necessary conditions of Jury: p(1) > 0 (no real root > 1), −p(−1) > 0 (none < −1).
            let (p1, pm1) = (peval(&from_tfs, 1.0), -peval(&from_tfs, -1.0));
            eprintln!(
                "  {:?}: rho = {:.6}, schur = {:?}, p(1) = {p1:.3e}, -p(-1) = {pm1:.3e}, critical Ts = {:?}",
                v.method, v.rho, v.schur, crit
            );
            assert!((v.rho - 1.0).abs() > 1e-6, "{label} {:?}: marginal ρ = {}", v.method, v.rho);
            assert_eq!(
                v.schur.is_ok(),
                v.rho < 1.0,
                "{label} {:?}: Schur–Cohn {:?} vs ρ = {}",
                v.method,
                v.schur,
                v.rho
            );
            assert_eq!(schur_cohn(&from_tfs).is_ok(), v.rho < 1.0);
            // the loss of stability at the critical Ts, confirmed by the TF route: stable 2 % below, not 2 % above
            if let Some(tc) = crit {
                for (f, want) in [(0.98, true), (1.02, false)] {
                    let c = loop_poly_from_tfs(b.jm, b.jl, ks, g, f * tc, v.method);
                    assert_eq!(schur_cohn(&c).is_ok(), want, "{label} {:?} at {f} x critical Ts {tc}", v.method);
                }
            }
        }
    }
}

/// Run the `MIPD` block and a `TwoMass` block in the master (Gauss–Seidel, `h = Ts`, limits ±1e300) after
/// a unit reference step and return the speed error `ωm − r` at every sample.
fn simulate(b: &torsion_blocks::plant::BenchParams, g: [f64; 4], method: Method, steps: u64) -> Vec<f64> {
    let mut plant = Instance::new("plant", create("TwoMass", &Args::new()).unwrap());
    for (n, x) in [("Jm", b.jm), ("Jl", b.jl), ("Ks", b.ks)] {
        plant.set(n, x).unwrap();
    }
    let mut ctl = Instance::new("ctl", create("MIPD", &Args::new()).unwrap());
    let vals = [("Ts", TS), ("method", method.code() as f64), ("Kp", g[0]), ("Ki", g[1]), ("Kd", g[2]), ("Td", g[3])];
    for (n, x) in vals.into_iter().chain([("u_max", 1e300), ("u_min", -1e300), ("r", 1.0), ("y", 0.0)]) {
        ctl.set(n, x).unwrap();
    }
    let mut sb = SystemBuilder::new();
    sb.add(plant).unwrap().add(ctl).unwrap();
    sb.connect("ctl.u", "plant.tau_m").unwrap().connect("plant.w_m", "ctl.y").unwrap();
    let rec = sb.observe(Recorder::new().record("plant.w_m", "w"));
    let mut sys = sb.build(TS, 0.0).unwrap();
    sys.run_steps(steps).unwrap_or_else(|e| panic!("{method:?}: {e}"));
    sys.observer(rec).unwrap().series("w").unwrap().iter().map(|w| w - 1.0).collect()
}

#[test]
fn master_simulation_of_the_blocks_grows_or_decays_at_the_predicted_spectral_radius() {
    let b = bench_q07964();
    let g = mipd_physical(b.jm, b.wa, b.q);
    for v in verdicts(b.jm, b.jl, b.ks, g, TS) {
        // a factor of about e^±15 between two windows one half-run apart, within f64 range
        let n = ((30.0 / v.rho.ln().abs()) as u64).clamp(200, 20_000);
        let e = simulate(&b, g, v.method, n);
        let w = 300.min(n as usize / 4);
        let env = |end: usize| e[end - w..end].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let (k1, k2) = (e.len() / 2, e.len());
        let rho_sim = (env(k2) / env(k1)).powf(1.0 / (k2 - k1) as f64);
        eprintln!(
            "{:?}: rho = {:.6}, simulated {:.6} over {n} steps, final |e| = {:.3e}",
            v.method,
            v.rho,
            rho_sim,
            env(k2)
        );
        assert!(
            (rho_sim.ln() - v.rho.ln()).abs() < 0.1 * v.rho.ln().abs(),
            "{:?}: simulated ρ {rho_sim} vs {}",
            v.method,
            v.rho
        );
        if v.rho < 1.0 {
            assert!(env(k2) < 1e-5, "{:?}: settled, |e| = {}", v.method, env(k2));
        } else {
            assert!(env(k2) > 1e5, "{:?}: diverged, |e| = {}", v.method, env(k2));
        }
    }
}
