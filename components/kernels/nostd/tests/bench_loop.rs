//! The no_std IP bench loop on the kernels (`torsion_kernels_nostd::run`, with `libm`) against the
//! library blocks (`Step`, `IP`/`MIP`/`MIPD`, `Encoder`, `TwoMass` with std math) stepped by hand
//! in the master's Gauss–Seidel order: the same numbers bit for bit, for the three controllers and
//! the three anti-windup settings. Together with `math_impls.rs` this is the evidence that firmware
//! built on the kernels with `libm` reproduces the simulation exactly when the loop uses only the
//! exact functions (`floor`, `round`); the transcendental ones are measured there.

use torsion_blocks::control::Ipd;
use torsion_blocks::lti::Method;
use torsion_blocks::plant::TwoMass;
use torsion_blocks::signal::{Encoder, Step};
use torsion_core::Block;
use torsion_design::Controller;
use torsion_kernels::{controller, encoder, sources, two_mass, zoh::Zoh, Libm, StdMath};
use torsion_kernels_nostd::{run, Bench};

const H: f64 = 1e-3;

fn configured<B: Block>(mut b: B, set: &[(&str, f64)]) -> (B, Vec<f64>) {
    let mut v = b.spec().start_values();
    for (n, x) in set {
        v[b.spec().vr(n).unwrap_or_else(|| panic!("no {n}")) as usize] = *x;
    }
    b.configure(&v).unwrap();
    b.initialize(0.0, &mut v).unwrap();
    (b, v)
}

/// The bench gains: 000 eqs. 7–10 denormalized for the default plant (IP: 000 eq. 23; the m-IP
/// and m-IPD settings are of the same order, with a filter and a derivative term).
fn gains(kind: Controller) -> Vec<(&'static str, f64)> {
    let mut g = vec![("Kp", 0.07244), ("Ki", 0.21128), ("u_min", -3.84), ("u_max", 3.84)];
    if kind != Controller::Ip {
        g.push(("Td", 4e-3));
    }
    if kind == Controller::Mipd {
        g.push(("Kd", -2e-5));
    }
    g
}

/// `[ωm, ωl, φm, τm]` of the blocks after `steps` steps, and the kernels' loop configured from them.
fn blocks(kind: Controller, aw: f64, steps: u64) -> ([f64; 4], Bench) {
    let (mut src, mut vr) = configured(Step::new(), &[("amplitude", 10.0)]);
    let mut set = gains(kind);
    set.extend([("aw", aw), ("Kaw", 200.0)]);
    let (mut ctrl, mut vc) = configured(Ipd::new(kind), &set);
    let (mut enc, mut ve) = configured(Encoder::new(), &[]);
    let (mut plant, mut vp) = configured(TwoMass::new(), &[]);
    let mut x0 = Vec::new();
    ctrl.state(&mut x0).unwrap();
    let d = TwoMass::state_space(vp[TwoMass::JM], vp[TwoMass::JL], vp[TwoMass::KS], 0.0, 0.0, 0.0)
        .discretize(H, Method::Zoh)
        .unwrap();
    let mut zoh = Zoh::<4>::default();
    for i in 0..4 {
        for j in 0..4 {
            zoh.ad[i][j] = d.ad[(i, j)];
        }
        zoh.bd[i] = [d.bd[(i, 0)], d.bd[(i, 1)]];
    }
    let bench = Bench {
        reference: sources::Step { t_step: 0.0, y0: 0.0, amplitude: 10.0 },
        ctrl: *ctrl.mats(),
        limits: controller::Limits {
            u_min: -3.84,
            u_max: 3.84,
            aw: controller::AntiWindup::from_aw(aw).unwrap(),
            kaw: 200.0,
        },
        ctrl_x0: [x0[0], x0.get(1).copied().unwrap_or(0.0)],
        enc: encoder::Params { ts: H, ppr: 8000.0 },
        plant: two_mass::Params { zoh, ks: vp[TwoMass::KS], b: 0.0 },
        h: H,
    };
    let comm =
        |t: f64, ctrl: &mut Ipd, enc: &mut Encoder, vr: &[f64], vc: &mut [f64], ve: &mut [f64], vp: &mut [f64]| {
            ve[Encoder::PHI] = vp[TwoMass::PHI_M];
            enc.evaluate(t, ve).unwrap();
            vc[Ipd::R] = vr[Step::Y];
            vc[Ipd::Y] = ve[Encoder::W];
            ctrl.evaluate(t, vc).unwrap();
            vp[TwoMass::TAU_M] = vc[Ipd::U];
        };
    comm(0.0, &mut ctrl, &mut enc, &vr, &mut vc, &mut ve, &mut vp);
    for k in 0..steps {
        let t = (k as f64) * H;
        src.do_step(t, H, &mut vr).unwrap();
        ctrl.do_step(t, H, &mut vc).unwrap();
        enc.do_step(t, H, &mut ve).unwrap();
        plant.do_step(t, H, &mut vp).unwrap();
        comm(((k + 1) as f64) * H, &mut ctrl, &mut enc, &vr, &mut vc, &mut ve, &mut vp);
    }
    ([vp[TwoMass::W_M], vp[TwoMass::W_L], vp[TwoMass::PHI_M], vp[TwoMass::TAU_M]], bench)
}

#[test]
fn the_kernel_loop_with_libm_equals_the_library_blocks_bit_for_bit() {
    let steps = 4000; // 4 s: the step response of 000 Fig. 13 settles, the limit is hit first
    for kind in Controller::ALL {
        for aw in [0.0, 1.0, 2.0] {
            let (want, bench) = blocks(kind, aw, steps);
            for got in [run::<Libm>(&bench, steps), run::<StdMath>(&bench, steps)] {
                assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "{kind} aw = {aw}: {got:?} vs {want:?}");
            }
            // the loop did something: the motor follows the 10 rad/s step, the limit was active
            assert!((want[0] - 10.0).abs() < 0.8, "{kind} aw = {aw}: w_m = {}", want[0]);
            assert!(want[2] > 30.0, "{kind} aw = {aw}: phi_m = {}", want[2]);
        }
    }
}
