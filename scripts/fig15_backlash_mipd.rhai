// 000 Fig. 15: robustness against a large gear backlash at q = 0.7964 (m = 2, n = 0).
// (a) m-IPD without backlash works; (b) m-IPD with a large backlash "actually becomes unstable";
// (c) IP and (d) m-IP with the same backlash stay bounded ("a much better robustness").
//
// Layout (the gear between rotor and drive-side flywheels, as on the bench; motor side):
//   rotor Inertia Jm0 — gear Backlash (α, Km, cm) — drive Inertia — Shaft ks — load Inertia
// with a stiff gear mesh Km = 10⁴·ks = 6126 N·m/rad (mesh mode ω_g = 3350 rad/s, above the
// 1 ms Nyquist frequency) and damping ratio 0.1. The split layout's suggested Km = 100 ks
// (ω_g = 335 rad/s) destabilizes the m-IPD even without backlash (asserted below): its D term is
// a positive acceleration feedback that cancels 87 % of jm (K_d* = −0.694 against q = 0.796),
// more than the 16 % of the rotor alone, so the loop must not see the rotor decouple from the
// drive side within its bandwidth 1/T_d ≈ 1000 rad/s. Backlash half-gap α = 0.02 rad (motor
// side; 1.15° total play at the gear output). Controllers discretized by backward Euler
// (method 1): the one that keeps the m-IPD (T_d = 0.97 ms ≈ Ts) stable here; forward Euler and
// ZOH do not (asserted below). Base step 50 µs (ω_g h = 0.17), recorded every 1 ms.
// Judged on the applied torque tau and the motor speed w_m in the last second (1.5–2.5 s), and on the
// load speed for "works". Rerun at step ×0.5, ×2.5 and base step ×0.5, and with α ×0.5, ×2.5.

let b = bench(2, 0);
let g_ip = design_ip(b.q).physical(b);
let g_mip = design_mip(b.q).physical(b);
let g_mipd = design_mipd(b.q).physical(b);
let t_step = 0.1;
let t_end = 2.5;
let alpha = 0.02;
let km_factor = 1.0e4;
let settings = [
    #{ label: "base", step: 20.0, h: 5e-5 },
    #{ label: "step_half", step: 10.0, h: 5e-5 },
    #{ label: "step_x2.5", step: 50.0, h: 5e-5 },
    #{ label: "h_half", step: 20.0, h: 2.5e-5 },
];

// Split-layout bench with mesh stiffness km_factor·ks and mesh damping ratio 0.1.
fn split_run(b, kind, g, amp, t_step, h, alpha, method, km_factor, t_end, name) {
    let sys = bench_system(b, kind, g, #{ step: amp, t_step: t_step, h: h, method: method,
                                          split: true, backlash: alpha });
    let km = km_factor * b.ks;
    let wg = sqrt(km * (1.0 / b.jm0 + 1.0 / b.j_drive));
    let jg = b.jm0 * b.j_drive / (b.jm0 + b.j_drive);
    sys.set("gear.Km", km);
    sys.set("gear.cm", 2.0 * 0.1 * wg * jg);
    sys.every(to_int(b.ts / h + 0.5));
    sys.run(t_end, name)
}

fn late(r, alias, t_end) {
    r[alias].window(t_end - 1.0, t_end)
}

for s in settings {
    let tag = " [" + s.label + "]";
    let a = s.step;
    let r0 = split_run(b, "MIPD", g_mipd, a, t_step, s.h, 0.0, 1, km_factor, t_end, "mipd_no_backlash_" + s.label);
    let r1 = split_run(b, "MIPD", g_mipd, a, t_step, s.h, alpha, 1, km_factor, t_end, "mipd_backlash_" + s.label);
    let r2 = split_run(b, "IP", g_ip, a, t_step, s.h, alpha, 1, km_factor, t_end, "ip_backlash_" + s.label);
    let r3 = split_run(b, "MIP", g_mip, a, t_step, s.h, alpha, 1, km_factor, t_end, "mip_backlash_" + s.label);
    let lim = b.torque_limit;

    // (a) m-IPD without backlash works: load speed settles without overshoot, torque never at the limit
    let info0 = step_info(r0["w_l"], #{ t_step: t_step, final: a });
    let sat0 = frac_at_limit(late(r0, "tau", t_end), lim, 0.01);
    let wl0 = peak_to_peak(late(r0, "w_l", t_end)) / a;
    // (b) with backlash: torque chatter at the limit, large motor-speed oscillation
    let sat1 = frac_at_limit(late(r1, "tau", t_end), lim, 0.01);
    let wm1 = peak_to_peak(late(r1, "w_m", t_end));
    // (c), (d) IP and m-IP with the same backlash: bounded
    let sat2 = frac_at_limit(late(r2, "tau", t_end), lim, 0.01);
    let sat3 = frac_at_limit(late(r3, "tau", t_end), lim, 0.01);
    let wm2 = peak_to_peak(late(r2, "w_m", t_end));
    let wm3 = peak_to_peak(late(r3, "w_m", t_end));
    let wl2 = peak_to_peak(late(r2, "w_l", t_end)) / a;
    let wl3 = peak_to_peak(late(r3, "w_l", t_end)) / a;
    let tau2 = late(r2, "tau", t_end).abs().max();
    let tau3 = late(r3, "tau", t_end).abs().max();
    if s.label == "base" {
        metric("mIPD_noBL_overshoot_wl", info0.overshoot, "%");
        metric("mIPD_noBL_settling_wl", info0.settling_time, "s");
        // encoder-quantization chatter of the m-IPD torque (K_d/T_d = 3.6 N.m.s/rad times 0.785 rad/s)
        metric("mIPD_noBL_tau_std", std(late(r0, "tau", t_end)), "N.m");
        metric("mIPD_BL_frac_at_limit", sat1, "");
        metric("mIPD_BL_p2p_wm", wm1, "rad/s");
        metric("IP_BL_p2p_wm", wm2, "rad/s");
        metric("mIP_BL_p2p_wm", wm3, "rad/s");
        plot_speeds(r0, "fig15a_mipd_no_backlash", "m-IPD without backlash, q = 0.7964 (000 Fig. 15a)");
        plot_speeds(r1, "fig15b_mipd_backlash", "m-IPD with backlash 0.02 rad (000 Fig. 15b)");
        plot_speeds(r2, "fig15c_ip_backlash", "IP with backlash 0.02 rad (000 Fig. 15c)");
        plot_speeds(r3, "fig15d_mip_backlash", "m-IP with backlash 0.02 rad (000 Fig. 15d)");
        let f = figure("fig15_torque", "Applied torque with backlash 0.02 rad, q = 0.7964 (000 Fig. 15)");
        f.line(r1, "tau", "m-IPD");
        f.line(r2, "tau", "IP");
        f.line(r3, "tau", "m-IP");
        f.labels("time [s]", "torque [N.m]");
        f.save();
    }
    // (a) measured: overshoot 0.0-0.1 %, settling 0.30 s, late p2p(w_l) <= 0.1 % of the step, no limit
    assert_lt("m-IPD without backlash: load overshoot [%]" + tag, info0.overshoot, 2.0);
    assert_lt("m-IPD without backlash: load 2 % settling time [s]" + tag, info0.settling_time, 1.0);
    assert_lt("m-IPD without backlash: late load p2p / step" + tag, wl0, 0.02);
    assert_lt("m-IPD without backlash: late fraction of time at the torque limit" + tag, sat0, 0.01);
    // (b) measured: 99-100 % of the last second at the limit (bang-bang torque chatter), motor-speed
    // p2p 37-201 rad/s, i.e. 47-256 encoder quanta and 39-463 times that of IP / m-IP
    assert_gt("m-IPD with backlash: late fraction of time at the torque limit" + tag, sat1, 0.5);
    assert_gt("m-IPD with backlash: late motor-speed p2p / encoder quantum" + tag, wm1 / b.speed_quantum, 3.0);
    assert_gt("m-IPD with backlash: late motor-speed p2p / max(IP, m-IP)" + tag, wm1 / max(wm2, wm3), 10.0);
    // (c), (d) measured: never at the limit, late |tau| <= 0.11 N.m, motor p2p <= 0.05 x step,
    // load p2p <= 0.115 x step (a limit cycle of drive side + load inside the gap, undamped shaft)
    assert_lt("IP with backlash: late fraction at the torque limit" + tag, sat2, 0.01);
    assert_lt("m-IP with backlash: late fraction at the torque limit" + tag, sat3, 0.01);
    assert_lt("IP with backlash: late |tau| max [N.m]" + tag, tau2, 0.5 * lim);
    assert_lt("m-IP with backlash: late |tau| max [N.m]" + tag, tau3, 0.5 * lim);
    assert_lt("IP with backlash: late motor-speed p2p / step" + tag, wm2 / a, 0.25);
    assert_lt("m-IP with backlash: late motor-speed p2p / step" + tag, wm3 / a, 0.25);
    assert_lt("IP with backlash: late load-speed p2p / step" + tag, wl2, 0.25);
    assert_lt("m-IP with backlash: late load-speed p2p / step" + tag, wl3, 0.25);
}

// The backlash itself halved and 2.5x (base step and amplitude): the same split of outcomes.
for k in [0.5, 2.5] {
    let al = k * alpha;
    let tag = " [alpha " + al + " rad]";
    let r1 = split_run(b, "MIPD", g_mipd, 20.0, t_step, 5e-5, al, 1, km_factor, t_end, "mipd_backlash_x" + k);
    let r2 = split_run(b, "IP", g_ip, 20.0, t_step, 5e-5, al, 1, km_factor, t_end, "ip_backlash_x" + k);
    let r3 = split_run(b, "MIP", g_mip, 20.0, t_step, 5e-5, al, 1, km_factor, t_end, "mip_backlash_x" + k);
    assert_gt("m-IPD with backlash: late fraction at the torque limit" + tag,
              frac_at_limit(late(r1, "tau", t_end), b.torque_limit, 0.01), 0.5);
    assert_lt("IP with backlash: late fraction at the torque limit" + tag,
              frac_at_limit(late(r2, "tau", t_end), b.torque_limit, 0.01), 0.01);
    assert_lt("m-IP with backlash: late fraction at the torque limit" + tag,
              frac_at_limit(late(r3, "tau", t_end), b.torque_limit, 0.01), 0.01);
    assert_lt("IP with backlash: late load-speed p2p / step" + tag, peak_to_peak(late(r2, "w_l", t_end)) / 20.0, 0.25);
    assert_lt("m-IP with backlash: late load-speed p2p / step" + tag, peak_to_peak(late(r3, "w_l", t_end)) / 20.0, 0.25);
}

// Why these settings (base setting only). Discretization of the m-IPD without backlash:
// backward Euler (above) is stable; forward Euler (2) and ZOH (3) are not.
for m in [2, 3] {
    let r = split_run(b, "MIPD", g_mipd, 20.0, t_step, 5e-5, 0.0, m, km_factor, t_end, "mipd_no_backlash_method" + m);
    let sat = frac_at_limit(late(r, "tau", t_end), b.torque_limit, 0.01);
    metric("mIPD_noBL_method" + m + "_frac_at_limit", sat, "");
    assert_gt("m-IPD without backlash, method " + m + ": unstable (late fraction at the limit)", sat, 0.5);
}
// The split layout's suggested mesh Km = 100 ks: the m-IPD is unstable even without backlash.
let r = split_run(b, "MIPD", g_mipd, 20.0, t_step, 5e-5, 0.0, 1, 100.0, t_end, "mipd_no_backlash_km100");
let sat = frac_at_limit(late(r, "tau", t_end), b.torque_limit, 0.01);
metric("mIPD_noBL_km100_frac_at_limit", sat, "");
assert_gt("m-IPD without backlash, Km = 100 ks: unstable (late fraction at the limit)", sat, 0.5);
