// 000 Fig. 14 (a, b): IP vs m-IP on the test bench at q = 0.7964 (m = 2, n = 0): "for a large q,
// 0.7964, both the IP and m-IP controllers are not effective anymore. However, the responses of
// the m-IP control are better".
//
// Bench as in fig13 (docs/reproduction.md). Step 20 rad/s at t = 0.1 s (IP command peak
// 0.54 N·m, 14 % of the limit). "Not effective" is judged against Fig. 13 (IP at q = 0.2751:
// residual p2p 0.33 %, settling 7.3/ω_a): here both keep a residual load-speed oscillation above
// 5 % of the step in t* = ω_a t ∈ [10, 30] and settle (2 %) only after more than twice Fig. 13's
// normalized time. "m-IP better": smaller overshoot, residual oscillation and settling time.
// Rerun at step ×0.5, ×2.5 and base step ×0.5.

let b = bench(2, 0);
let g_ip = design_ip(b.q).physical(b);
let g_mip = design_mip(b.q).physical(b);
let t_step = 0.1;
let t_end = 3.0;
// Fig. 13's reference: IP at q = 0.2751, same step, normalized settling (7.26; fig13 asserts < 10)
let b13 = bench(0, 5);
let r13 = bench_system(b13, "IP", design_ip(b13.q).physical(b13), #{ step: 20.0, t_step: t_step, method: 1 })
    .run(t_end, "ip_q02751_reference");
let fig13_ts_norm = step_info(r13["w_l"], #{ t_step: t_step, final: 20.0 }).settling_time * b13.wa;
metric("fig13_settling_norm", fig13_ts_norm, "1/wa");
let settings = [
    #{ label: "base", step: 20.0, h: 1e-3 },
    #{ label: "step_half", step: 10.0, h: 1e-3 },
    #{ label: "step_x2.5", step: 50.0, h: 1e-3 },
    #{ label: "h_half", step: 20.0, h: 5e-4 },
];

fn load_metrics(r, b, amp, t_step) {
    let info = step_info(r["w_l"], #{ t_step: t_step, final: amp });
    let resid = peak_to_peak(r["w_l"].window(t_step + 10.0 / b.wa, t_step + 30.0 / b.wa)) / amp * 100.0;
    #{ os: info.overshoot, ts: info.settling_time, ts_norm: info.settling_time * b.wa, resid: resid,
       tau_max: r["tau_cmd"].abs().max() }
}

for s in settings {
    let tag = " [" + s.label + "]";
    let opts = #{ step: s.step, t_step: t_step, h: s.h, method: 1 };
    let r_ip = bench_system(b, "IP", g_ip, opts).run(t_end, "ip_q07964_" + s.label);
    let r_mip = bench_system(b, "MIP", g_mip, opts).run(t_end, "mip_q07964_" + s.label);
    let ip = load_metrics(r_ip, b, s.step, t_step);
    let mip = load_metrics(r_mip, b, s.step, t_step);
    if s.label == "base" {
        metric("overshoot_wl_IP", ip.os, "%");
        metric("overshoot_wl_mIP", mip.os, "%");
        metric("resid_p2p_IP", ip.resid, "%");
        metric("resid_p2p_mIP", mip.resid, "%");
        metric("settling_norm_IP", ip.ts_norm, "1/wa");
        metric("settling_norm_mIP", mip.ts_norm, "1/wa");
        plot_speeds(r_ip, "fig14a_ip_q07964", "IP, q = 0.7964 (000 Fig. 14a)");
        plot_speeds(r_mip, "fig14b_mip_q07964", "m-IP, q = 0.7964 (000 Fig. 14b)");
    }
    assert_lt("IP command below half the torque limit" + tag, ip.tau_max, 0.5 * b.torque_limit);
    assert_lt("m-IP command below half the torque limit" + tag, mip.tau_max, 0.5 * b.torque_limit);
    // neither effective: measured residual p2p 15.2 % (IP), 10.7 % (m-IP)
    assert_gt("IP residual load oscillation p2p [%] (not effective)" + tag, ip.resid, 5.0);
    assert_gt("m-IP residual load oscillation p2p [%] (not effective)" + tag, mip.resid, 5.0);
    // measured 26.5 and 20.5 normalized units vs Fig. 13's 7.27
    assert_gt("IP settling x wa over twice Fig. 13's" + tag, ip.ts_norm, 2.0 * fig13_ts_norm);
    assert_gt("m-IP settling x wa over twice Fig. 13's" + tag, mip.ts_norm, 2.0 * fig13_ts_norm);
    // m-IP the better: measured ratios 0.71 (overshoot 6.15/8.69), 0.71 (residual), 0.78 (settling)
    assert_lt("m-IP/IP load-speed overshoot ratio (m-IP better)" + tag, mip.os / ip.os, 0.85);
    assert_lt("m-IP/IP residual oscillation ratio (m-IP better)" + tag, mip.resid / ip.resid, 0.85);
    assert_lt("m-IP/IP settling-time ratio (m-IP better)" + tag, mip.ts / ip.ts, 0.9);
}
