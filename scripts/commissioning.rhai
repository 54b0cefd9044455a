// Commissioning of 000's test bench from a measured record (issue 20, docs/commissioning.md):
// measure -> identify -> design -> check, the workflow of `torsion identify` and `torsion design`.
//
// Machine: the 000 Sec. IV bench (m, n) = (0, 5) with the 4 mm shaft, referred to the motor side
// (q = 0.2751, w_a = 10.31 rad/s, w_r = 19.66 rad/s), with a light shaft damping xi_z = 0.01 that
// the paper's ideal model leaves out (b = 2 xi_z sqrt(Ks Jl); 001's PI design needs xi_z > 0),
// the 8000-ppr motor encoder (count-difference speed) and 1 ms sampling.
//
// 1. Measure: the speed loop is held at 0 by a slow PI (PI2DoF, crossover 3 rad/s from the total
//    inertia alone, below any mode), a +-0.5 N.m PRBS (Prbs: 17-bit register, one bit per sample)
//    is added to its torque through a Sum, and torque, excitation and encoder speed are recorded
//    for 60 s after a 1 s run-in. (The plant is linear, so the operating speed does not matter
//    here; on a machine with Coulomb friction run at an offset speed.)
// 2. Identify: identify(t, torque, speed, #{ excitation, nfft: 8192 }): the closed-loop estimate
//    S_ey/S_eu (Welch, 8192-sample segments: 0.77 rad/s bins), the fit of 001 eq. 8 and |delta|.
// 3. Design IP (000 eq. 23), m-IP (000 eq. 41) and PI (001 eqs. 15-16, w* = argmax J1 at w_p = 1)
//    from the identified parameters and, as the reference, from the true plant; the bench's torque
//    limit (3.84 N.m) and encoder are in the loop.
// 4. Check: each tuned loop (design_system: the system.json of `torsion design`) runs on the TRUE
//    plant; its load-speed step (20 rad/s) must match the loop designed from the true plant.
// 5. The robust PI: designed with the identified |delta|, w* is capped at w_delta_max (001 eq. 24);
//    on the true plant its step must be the one the design predicts.
//
// Named tolerances below (each assert names its own). Measured at the base setting: Jm 0.03 %,
// Ks 0.01 %, w_a 0.003 % off; gains within 0.011 %; rise/settling within 1e-4 relative; over all
// settings the largest parameter error is 0.6 % (Jl, 40 s record), the largest gain error 0.25 %
// and the largest settling-time error 0.7 %. The robust PI's w* is 4.4 rad/s at the base setting and 1.6-4.4 rad/s over the settings
// (|delta| is largest at the lightly damped antiresonance, where 0.77 rad/s bins do not resolve
// the 0.2 rad/s wide dip: docs/commissioning.md); its simulated step is within 0.6 % (times) and
// 0.3 points (overshoot) of the prediction.
// Rerun at neighbouring settings (a second PRBS seed, a 40 s record, half the PRBS amplitude):
// the outcome must hold at each.

let b = bench(0, 5);
let xi_z = 0.01;
let truth = #{ Jm: b.jm, Jl: b.jl, Ks: b.ks, b: 2.0 * xi_z * sqrt(b.ks * b.jl), bm: 0.0, bl: 0.0 };
let ts = b.ts;
let step = 20.0;

// tolerances
let ID_J_TOL = 0.03;     // Jm, Jl, Ks (relative; issue 20's identification target)
let ID_W_TOL = 0.01;     // w_r, w_a (relative)
let GAIN_TOL = 0.01;     // Kp, Ki, Td of the identified design vs the true-plant design (relative)
let TIME_TOL = 0.01;     // rise and 2 % settling time of the simulated load speed (relative, + 2 Ts)
let OS_TOL = 0.5;        // overshoot of the simulated load speed (percentage points)
let PRED_TIME_TOL = 0.02; // robust PI: simulated rise/settling time vs the design's prediction (relative, + 2 Ts)
let PRED_OS_TOL = 1.0;   // robust PI: simulated overshoot vs the prediction (percentage points)
let TAU_MARGIN = 0.5;    // the experiment's torque stays below this fraction of the limit

// experiment loop: crossover wc from the total inertia, Ki = Kp wc/5
let wc = 3.0;
let kp_exp = (b.jm + b.jl) * wc;
let ki_exp = kp_exp * wc / 5.0;
let t_run_in = 1.0;

let settings = [
    #{ label: "base", seed: 1, t_rec: 60.0, amplitude: 0.5 },
    #{ label: "seed2", seed: 4242, t_rec: 60.0, amplitude: 0.5 },
    #{ label: "rec40s", seed: 1, t_rec: 40.0, amplitude: 0.5 },
    #{ label: "amp_half", seed: 1, t_rec: 60.0, amplitude: 0.25 },
];
let kinds = ["IP", "MIP", "PI"];
let opts = #{ encoder: b.ppr, limit: b.torque_limit, step: step };
let pi_opts = #{ encoder: b.ppr, limit: b.torque_limit, step: step, wp: 1.0 };

// the designs from the true plant (the reference every identified design is held to)
let reference = #{};
for kind in kinds {
    let o = if kind == "PI" { pi_opts } else { opts };
    let d = design(#{ params: truth }, kind, o);
    let r = design_system(#{ params: truth }, kind, o).run(d.stop_time, "step_" + kind + "_true");
    reference[kind] = #{ design: d, run: r, info: step_info(r["w_l"], #{ final: step }) };
}

for s in settings {
    let tag = " [" + s.label + "]";
    // 1. measure
    let sys = system(ts);
    sys.add("plant", "TwoMass", truth);
    sys.add("enc", "Encoder", #{ Ts: ts, ppr: b.ppr });
    sys.add("ctrl", "PI2DoF", #{ Ts: ts, Kp: kp_exp, Ki: ki_exp });
    sys.add("prbs", "Prbs", #{ Ts: ts, n: 17, bit_samples: 1, amplitude: s.amplitude, seed: s.seed });
    sys.add("sum", "Sum", #{ signs: "++" });
    sys.connect("plant.phi_m", "enc.phi");
    sys.connect("enc.w", "ctrl.y");
    sys.connect("ctrl.u", "sum.u1");
    sys.connect("prbs.y", "sum.u2");
    sys.connect("sum.y", "plant.tau_m");
    sys.record("prbs.y", "e");
    sys.record("sum.y", "tau");
    sys.record("enc.w", "w_meas");
    sys.record("plant.w_m", "w_m");
    let t_end = t_run_in + s.t_rec;
    let rec = sys.run(t_end, "record_" + s.label);
    let e = rec["e"].window(t_run_in + 0.5 * ts, t_end);
    let u = rec["tau"].window(t_run_in + 0.5 * ts, t_end);
    let y = rec["w_meas"].window(t_run_in + 0.5 * ts, t_end);
    assert_lt("experiment torque below half the limit (linear range)" + tag, rec["tau"].abs().max(),
              TAU_MARGIN * b.torque_limit);

    // 2. identify
    let id = if s.label == "base" {
        identify(u.time, u, y, #{ excitation: e, nfft: 8192, figure: "frf" })
    } else {
        identify(u.time, u, y, #{ excitation: e, nfft: 8192 })
    };
    let p = id.params;
    assert_true("closed-loop estimate S_ey/S_eu" + tag, id.fit.estimator == "S_ey/S_eu");
    for k in ["Jm", "Jl", "Ks"] {
        assert_lt("identified " + k + " within ID_J_TOL" + tag, abs(p[k] / truth[k] - 1.0), ID_J_TOL);
    }
    assert_lt("identified w_r within ID_W_TOL" + tag, abs(id.wr / b.wr - 1.0), ID_W_TOL);
    assert_lt("identified w_a within ID_W_TOL" + tag, abs(id.wa / b.wa - 1.0), ID_W_TOL);
    // row 1 the true plant, row 2 the identified one
    write_csv("plant_" + s.label, ["Jm", "Jl", "Ks", "b", "bm", "bl", "wr", "wa"],
              [[truth.Jm, p.Jm], [truth.Jl, p.Jl], [truth.Ks, p.Ks], [truth.b, p.b], [truth.bm, p.bm],
               [truth.bl, p.bl], [b.wr, id.wr], [b.wa, id.wa]]);
    write_csv("uncertainty_" + s.label, ["w", "delta"], [id.uncertainty.w, id.uncertainty.delta]);
    if s.label == "base" {
        metric("Jm_err", 100.0 * abs(p.Jm / truth.Jm - 1.0), "%");
        metric("Ks_err", 100.0 * abs(p.Ks / truth.Ks - 1.0), "%");
        metric("wa_err", 100.0 * abs(id.wa / b.wa - 1.0), "%");
        let f = figure("record_torque", "Identification experiment: torque = slow PI + PRBS (0.1 s of the record)");
        f.series(rec["tau"].window(t_run_in, t_run_in + 0.1), "torque tau [N.m]");
        f.series(rec["e"].window(t_run_in, t_run_in + 0.1), "excitation e (PRBS) [N.m]");
        f.labels("time [s]", "torque [N.m]");
        f.save();
        let f = figure("record_speed", "Identification experiment: motor speed (2 s of the record)");
        f.series(rec["w_meas"].window(t_run_in, t_run_in + 2.0), "encoder speed w_meas (8000 ppr, 1 ms)");
        f.series(rec["w_m"].window(t_run_in, t_run_in + 2.0), "true motor speed w_m");
        f.labels("time [s]", "speed [rad/s]");
        f.save();
        // |delta| in dB, with the sampling lag |exp(-i w Ts) - 1| that the continuous nominal leaves out
        let lw = [];
        let db = [];
        let lag = [];
        for i in 0..id.uncertainty.w.len() {
            let w = id.uncertainty.w[i];
            lw.push(log(w));
            db.push(20.0 * log(id.uncertainty.delta[i]));
            lag.push(20.0 * log(2.0 * sin(0.5 * w * ts)));
        }
        let f = figure("uncertainty", "Identified multiplicative uncertainty |delta| (001 eqs. 23-24)");
        f.xy(lw, db, "|delta| (smoothed upper bound, 2 sigma)");
        f.xy(lw, lag, "sampling lag |exp(-i w Ts) - 1|");
        f.labels("log10 frequency [rad/s]", "|delta| [dB]");
        f.save();
    }

    // 3. design and 4. check: the same rules as the true-plant designs (PI from the parameters)
    let cols = [[], [], [], [], [], [], [], [], [], [], [], [], []];
    let code = 0;
    for kind in kinds {
        code += 1;
        let o = if kind == "PI" { pi_opts } else { opts };
        let r0 = reference[kind];
        let plant = #{ params: p };
        let d = design(plant, kind, o);
        let k = kind + tag;
        assert_true(kind + " design from the identified plant is stable" + tag, d.stable);
        let g0 = r0.design.gains;
        assert_lt(k + ": Kp within GAIN_TOL of the true-plant design", abs(d.gains.kp / g0.kp - 1.0), GAIN_TOL);
        assert_lt(k + ": Ki within GAIN_TOL of the true-plant design", abs(d.gains.ki / g0.ki - 1.0), GAIN_TOL);
        if kind == "MIP" {
            assert_lt(k + ": Td within GAIN_TOL of the true-plant design", abs(d.gains.td / g0.td - 1.0), GAIN_TOL);
        }
        // the tuned loop on the true plant
        let sys = design_system(plant, kind, o);
        for n in ["Jm", "Jl", "Ks", "b", "bm", "bl"] { sys.set("plant." + n, truth[n]); }
        let r = sys.run(r0.design.stop_time, "step_" + kind + "_" + s.label);
        let info = step_info(r["w_l"], #{ final: step });
        let i0 = r0.info;
        assert_lt(k + ": rise time within TIME_TOL + 2 Ts", abs(info.rise_time - i0.rise_time),
                  TIME_TOL * i0.rise_time + 2.0 * ts);
        assert_lt(k + ": settling time within TIME_TOL + 2 Ts", abs(info.settling_time - i0.settling_time),
                  TIME_TOL * i0.settling_time + 2.0 * ts);
        assert_lt(k + ": overshoot within OS_TOL", abs(info.overshoot - i0.overshoot), OS_TOL);
        let row = [code, g0.kp, d.gains.kp, g0.ki, d.gains.ki, g0.td, d.gains.td, i0.rise_time, info.rise_time,
                   i0.settling_time, info.settling_time, i0.overshoot, info.overshoot];
        for j in 0..13 { cols[j].push(row[j]); }
        if s.label == "base" {
            metric(kind + "_kp_err", 100.0 * abs(d.gains.kp / g0.kp - 1.0), "%");
            let f = figure("step_" + kind, kind + " tuned from the identified plant vs from the true plant (on the true plant)");
            f.line(r0.run, "w_ref", "reference");
            f.line(r0.run, "w_l", "w_l, designed from the true plant");
            f.line(r, "w_l", "w_l, designed from the identified plant");
            f.labels("time [s]", "load speed [rad/s]");
            f.save();
        }
    }
    // one row per controller: 1 IP, 2 MIP, 3 PI
    write_csv("designs_" + s.label,
              ["controller", "kp_true", "kp_identified", "ki_true", "ki_identified", "td_true", "td_identified",
               "rise_true", "rise_identified", "settling_true", "settling_identified", "overshoot_true",
               "overshoot_identified"], cols);

    // the robust PI: the identified |delta| bounds w* (001 eq. 24)
    let d = design(id, "PI", pi_opts);
    let k = "robust PI" + tag;
    assert_true(k + ": stable", d.stable);
    assert_lt(k + ": ||T delta|| < 1 on the identified grid (eq. 24)", d.robust_norm, 1.0);
    assert_le(k + ": w* <= w_delta_max", d.w_star, d.w_delta_max);
    let sys = design_system(id, "PI", pi_opts);
    for n in ["Jm", "Jl", "Ks", "b", "bm", "bl"] { sys.set("plant." + n, truth[n]); }
    let r = sys.run(d.stop_time, "step_PI_robust_" + s.label);
    let info = step_info(r["w_l"], #{ final: step });
    let pr = d.predicted;
    print(s.label + " robust PI: w* = " + d.w_star + " rad/s (" + d.active_bound + "), w_delta_max = " + d.w_delta_max
          + ", sim rise " + info.rise_time + " s vs predicted " + pr.rise_time + ", settling " + info.settling_time
          + " vs " + pr.settling_time + ", overshoot " + info.overshoot + " vs " + pr.overshoot);
    assert_lt(k + ": rise time on the true plant within PRED_TIME_TOL + 2 Ts of the prediction",
              abs(info.rise_time - pr.rise_time), PRED_TIME_TOL * pr.rise_time + 2.0 * ts);
    assert_lt(k + ": settling time on the true plant within PRED_TIME_TOL + 2 Ts of the prediction",
              abs(info.settling_time - pr.settling_time), PRED_TIME_TOL * pr.settling_time + 2.0 * ts);
    assert_lt(k + ": overshoot on the true plant within PRED_OS_TOL of the prediction",
              abs(info.overshoot - pr.overshoot), PRED_OS_TOL);
    if s.label == "base" {
        metric("robust_PI_w_star", d.w_star, "rad/s");
        metric("w_delta_max", d.w_delta_max, "rad/s");
        let f = figure("step_PI_robust", "PI capped by the identified |delta| (001 eq. 24) vs the PI of the true plant");
        f.line(reference["PI"].run, "w_ref", "reference");
        f.line(reference["PI"].run, "w_l", "w_l, PI of the true plant (J1 argmax)");
        f.line(r, "w_l", "w_l, robust PI of the identified plant");
        f.labels("time [s]", "load speed [rad/s]");
        f.save();
    }
}
