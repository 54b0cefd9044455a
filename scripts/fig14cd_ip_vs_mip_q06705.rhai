// 000 Fig. 14 (c, d): IP vs m-IP on the test bench at q = 0.6705 (m = 2, n = 1): "for a larger q,
// 0.6705, the m-IP controller is more effective" — m-IP clearly better damped than IP.
//
// Bench as in fig13 (docs/reproduction.md): 1 ms, 8000-ppr encoder, ±3.84 N·m, backward-Euler
// controllers (method 1), gains of 000 eqs. 23 (IP) and 41 (m-IP) denormalized by eqs. 7–10.
// Step 20 rad/s at t = 0.1 s (IP command peak 0.48 N·m, 13 % of the limit). Judged on the load
// speed w_l: overshoot, residual oscillation in the normalized window t* = ω_a t ∈ [10, 30] and
// the 2 % settling time. Rerun at step ×0.5, ×2.5 and base step ×0.5.

let b = bench(2, 1);
let g_ip = design_ip(b.q).physical(b);
let g_mip = design_mip(b.q).physical(b);
let t_step = 0.1;
let t_end = 3.0;
let settings = [
    #{ label: "base", step: 20.0, h: 1e-3 },
    #{ label: "step_half", step: 10.0, h: 1e-3 },
    #{ label: "step_x2.5", step: 50.0, h: 1e-3 },
    #{ label: "h_half", step: 20.0, h: 5e-4 },
];

fn load_metrics(r, b, amp, t_step) {
    let info = step_info(r["w_l"], #{ t_step: t_step, final: amp });
    let resid = peak_to_peak(r["w_l"].window(t_step + 10.0 / b.wa, t_step + 30.0 / b.wa)) / amp * 100.0;
    #{ os: info.overshoot, ts: info.settling_time, resid: resid, tau_max: r["tau_cmd"].abs().max() }
}

for s in settings {
    let tag = " [" + s.label + "]";
    let opts = #{ step: s.step, t_step: t_step, h: s.h, method: 1 };
    let r_ip = bench_system(b, "IP", g_ip, opts).run(t_end, "ip_q06705_" + s.label);
    let r_mip = bench_system(b, "MIP", g_mip, opts).run(t_end, "mip_q06705_" + s.label);
    let ip = load_metrics(r_ip, b, s.step, t_step);
    let mip = load_metrics(r_mip, b, s.step, t_step);
    if s.label == "base" {
        metric("overshoot_wl_IP", ip.os, "%");
        metric("overshoot_wl_mIP", mip.os, "%");
        metric("resid_p2p_IP", ip.resid, "%");
        metric("resid_p2p_mIP", mip.resid, "%");
        metric("settling_IP", ip.ts, "s");
        metric("settling_mIP", mip.ts, "s");
        plot_speeds(r_ip, "fig14c_ip_q06705", "IP, q = 0.6705 (000 Fig. 14c)");
        plot_speeds(r_mip, "fig14d_mip_q06705", "m-IP, q = 0.6705 (000 Fig. 14d)");
    }
    assert_lt("IP command below half the torque limit" + tag, ip.tau_max, 0.5 * b.torque_limit);
    assert_lt("m-IP command below half the torque limit" + tag, mip.tau_max, 0.5 * b.torque_limit);
    // measured 3.84 % (IP) vs 1.82 % (m-IP): ratio 0.47
    assert_lt("m-IP/IP load-speed overshoot ratio (m-IP better damped)" + tag, mip.os / ip.os, 0.7);
    // measured 6.05 % vs 2.89 %: ratio 0.48
    assert_lt("m-IP/IP residual oscillation p2p ratio" + tag, mip.resid / ip.resid, 0.7);
    // measured 0.80 s vs 0.54 s: ratio 0.67
    assert_lt("m-IP/IP 2 % settling-time ratio" + tag, mip.ts / ip.ts, 0.85);
    // the IP response is visibly oscillatory here (unlike Fig. 13's 0.33 %)
    assert_gt("IP residual oscillation p2p [%] is visible" + tag, ip.resid, 3.0);
}
