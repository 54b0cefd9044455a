// 000 Fig. 13: IP control of the test bench at q = 0.2751 (m = 0 drive flywheels, n = 5 load
// flywheels, 4 mm shaft): "for a small q, 0.2751, the IP controller is enough" — a good, nearly
// non-oscillatory load-speed step response.
//
// Bench (000 Sec. IV, docs/reproduction.md): two-mass model referred to the motor side, 1 ms
// sampling, 8000-ppr motor encoder with count-difference speed, torque limit ±3.84 N·m, IP gains
// of 000 eq. 23 denormalized by eqs. 7–10, backward-Euler controller (method 1).
// Speed step 20 rad/s (motor side) at t = 0.1 s: the IP command peaks at 0.43 N·m, 11 % of the
// limit. Judged on the load speed w_l. Rerun at the neighbouring settings (step halved and
// 2.5×, base step halved): the outcome must hold at each.

let b = bench(0, 5);
let g = design_ip(b.q).physical(b);
let t_step = 0.1;
let t_end = 3.0;
let settings = [
    #{ label: "base", step: 20.0, h: 1e-3 },
    #{ label: "step_half", step: 10.0, h: 1e-3 },
    #{ label: "step_x2.5", step: 50.0, h: 1e-3 },
    #{ label: "h_half", step: 20.0, h: 5e-4 },
];

for s in settings {
    let sys = bench_system(b, "IP", g, #{ step: s.step, t_step: t_step, h: s.h, method: 1 });
    let r = sys.run(t_end, "ip_q02751_" + s.label);
    let info = step_info(r["w_l"], #{ t_step: t_step, final: s.step });
    // residual oscillation: peak-to-peak of w_l in the normalized window t* = ω_a t ∈ [10, 30]
    let resid = peak_to_peak(r["w_l"].window(t_step + 10.0 / b.wa, t_step + 30.0 / b.wa)) / s.step * 100.0;
    let ts_norm = info.settling_time * b.wa;
    let tau_max = r["tau_cmd"].abs().max();
    if s.label == "base" {
        metric("overshoot_wl", info.overshoot, "%");
        metric("settling_wl_norm", ts_norm, "1/wa");
        metric("resid_p2p_wl", resid, "%");
        metric("tau_cmd_max", tau_max, "N.m");
        plot_speeds(r, "fig13_ip_q02751", "IP, q = 0.2751 (000 Fig. 13), step " + s.step + " rad/s");
    }
    let tag = " [" + s.label + "]";
    // clear of the torque limit (the step is chosen so): measured 0.43 N.m at 20 rad/s
    assert_lt("IP command stays below half the torque limit" + tag, tau_max, 0.5 * b.torque_limit);
    // nearly no overshoot: measured 0.0 %
    assert_lt("load-speed overshoot [%] nearly none (Fig. 13)" + tag, info.overshoot, 2.0);
    // settles in ~7 normalized time units (measured 7.27): a good response
    assert_lt("load-speed 2 % settling time x wa (good response)" + tag, ts_norm, 10.0);
    // non-oscillatory: measured 0.33 % residual peak-to-peak in t* in [10, 30]
    assert_lt("residual load-speed oscillation p2p [%] (non-oscillatory)" + tag, resid, 2.0);
}
