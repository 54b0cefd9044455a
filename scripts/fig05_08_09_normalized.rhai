// 000 Figs. 5, 8 and 9: step responses of the normalized closed loops (plant P_n = (s*² + 1)/(q s*³ + s*),
// eq. 6; time in 1/ω_a), exact (cl_step), for the CRA designs of eq. 23 (IP), eq. 41 (m-IP) and
// Sec. III-C (m-IPD, γ = 2.5, 2, 2, 2).
//  Fig. 5 (IP, q = 0.1, 1/3, 0.5, 0.6): zero or nearly zero overshoot for small q; oscillatory for 0.5, 0.6.
//  Fig. 8 (m-IP, q = 1/3, 0.5, 0.6, 0.7): damping obviously improved over IP; q = 0.5 satisfactory;
//         0.6 and 0.7 oscillatory.
//  Fig. 9 (m-IP vs m-IPD, q = 0.7, 0.9): m-IPD significantly improved (with K_d* < 0).
// Measures on the load speed (the motor speed's overshoot is reported too): overshoot, the largest
// reversal max_{t1<t2}(y(t1) − y(t2)) (0 for a monotone response; it captures ripple during the
// rise as well as overshoot) and the 2 % settling time.

let t_end = 60.0;
let dt = 0.01;

fn max_reversal(s) {
    let mx = -1.0e300;
    let rev = 0.0;
    for v in s.values {
        if v > mx { mx = v; }
        if mx - v > rev { rev = mx - v; }
    }
    rev
}

fn response(kind, q, t_end, dt) {
    let g = if kind == "IP" { design_ip(q) } else if kind == "MIP" { design_mip(q) } else { design_mipd(q) };
    let yl = cl_step(kind, q, g, "load", t_end, dt);
    let ym = cl_step(kind, q, g, "motor", t_end, dt);
    let il = step_info(yl, #{ final: 1.0 });
    let im = step_info(ym, #{ final: 1.0 });
    #{ os: il.overshoot, os_m: im.overshoot, rev: max_reversal(yl) * 100.0, ts: il.settling_time,
       kd: g.kd, yl: yl, ym: ym }
}

let cases = [["IP", [0.1, 1.0 / 3.0, 0.5, 0.6]], ["MIP", [1.0 / 3.0, 0.5, 0.6, 0.7, 0.9]], ["MIPD", [0.7, 0.9]]];
let res = #{};
for c in cases {
    let kind = c[0];
    let f = figure("fig_" + kind + "_normalized", kind + " normalized load-speed step responses (000 Figs. 5, 8, 9)");
    for q in c[1] {
        let r = response(kind, q, t_end, dt);
        let key = kind + "_" + to_int((q * 1000.0).round());
        res[key] = r;
        metric(key + "_os", r.os, "%");
        metric(key + "_rev", r.rev, "%");
        f.series(r.yl, "q = " + q);
        print(key + ": load overshoot " + r.os + " %, motor overshoot " + r.os_m + " %, reversal " + r.rev
              + " %, settling " + r.ts + " (1/wa), Kd* " + r.kd);
    }
    f.labels("normalized time t* = wa t [-]", "load speed [-]");
    f.save();
}
let ip_01 = res["IP_100"]; let ip_13 = res["IP_333"]; let ip_05 = res["IP_500"]; let ip_06 = res["IP_600"];
let mip_13 = res["MIP_333"]; let mip_05 = res["MIP_500"]; let mip_06 = res["MIP_600"];
let mip_07 = res["MIP_700"]; let mip_09 = res["MIP_900"];
let mipd_07 = res["MIPD_700"]; let mipd_09 = res["MIPD_900"];

// Fig. 5. Measured: load overshoot 0.44 % (q = 0.1), 0.04 % (1/3); motor 0.16 %, 0.03 %.
assert_lt("Fig. 5 IP q = 0.1: load overshoot [%] nearly zero", ip_01.os, 1.0);
assert_lt("Fig. 5 IP q = 1/3: load overshoot [%] nearly zero", ip_13.os, 1.0);
assert_lt("Fig. 5 IP q = 0.1: motor overshoot [%] nearly zero", ip_01.os_m, 1.0);
assert_lt("Fig. 5 IP q = 1/3: motor overshoot [%] nearly zero", ip_13.os_m, 1.0);
// Measured reversal 3.25 % at q = 0.6 against 0.73 % (0.1) and 0.04 % (1/3); 0.92 % at q = 0.5.
assert_gt("Fig. 5 IP q = 0.6: load reversal [%] (oscillatory)", ip_06.rev, 2.0);
assert_gt("Fig. 5 IP q = 0.6: reversal / max(q = 0.1, 1/3)", ip_06.rev / max(ip_01.rev, ip_13.rev), 3.0);
assert_gt("Fig. 5 IP q = 0.5: reversal / reversal(q = 1/3)", ip_05.rev / ip_13.rev, 10.0);
// Measured settling 11.27 (q = 0.6) vs 7.64 (q = 1/3).
assert_gt("Fig. 5 IP: settling(q = 0.6) / settling(q = 1/3)", ip_06.ts / ip_13.ts, 1.3);

// Fig. 8. Measured reversal m-IP/IP: 0.069/0.92 (q = 0.5), 0.98/3.25 (q = 0.6).
assert_lt("Fig. 8 m-IP vs IP q = 0.5: reversal ratio (damping improved)", mip_05.rev / ip_05.rev, 0.5);
assert_lt("Fig. 8 m-IP vs IP q = 0.6: reversal ratio (damping improved)", mip_06.rev / ip_06.rev, 0.5);
assert_lt("Fig. 8 m-IP q = 1/3: load overshoot [%]", mip_13.os, 0.5);
// q = 0.5 satisfactory: measured overshoot 0.07 %, settling 8.92.
assert_lt("Fig. 8 m-IP q = 0.5: load overshoot [%] small", mip_05.os, 0.5);
assert_lt("Fig. 8 m-IP q = 0.5: settling time x wa short", mip_05.ts, 10.0);
// q = 0.6, 0.7 oscillatory: measured reversal 4.44 % (0.7), 0.98 % (0.6) vs 0.069 % (0.5).
assert_gt("Fig. 8 m-IP q = 0.7: load reversal [%] (oscillatory)", mip_07.rev, 2.0);
assert_gt("Fig. 8 m-IP q = 0.6: reversal / reversal(q = 0.5)", mip_06.rev / mip_05.rev, 5.0);

// Fig. 9. Measured m-IPD overshoot 0.00 %, reversal 0.000 %, settling 7.88 / 7.78 vs m-IP 11.69 / 54.1.
assert_lt("Fig. 9 m-IPD q = 0.7: load overshoot [%]", mipd_07.os, 0.5);
assert_lt("Fig. 9 m-IPD q = 0.9: load overshoot [%]", mipd_09.os, 0.5);
assert_lt("Fig. 9 m-IPD q = 0.9: load reversal [%]", mipd_09.rev, 0.1);
assert_lt("Fig. 9 q = 0.7: settling m-IPD / m-IP", mipd_07.ts / mip_07.ts, 0.8);
assert_lt("Fig. 9 q = 0.9: settling m-IPD / m-IP", mipd_09.ts / mip_09.ts, 0.5);
assert_gt("Fig. 9 m-IP q = 0.9: load overshoot [%] (oscillatory)", mip_09.os, 5.0);
// Sec. III-C: the m-IPD needs K_d* < 0 (positive D feedback): -0.547 (0.7), -0.850 (0.9).
assert_lt("m-IPD q = 0.7: K_d* < 0", mipd_07.kd, 0.0);
assert_lt("m-IPD q = 0.9: K_d* < 0", mipd_09.kd, 0.0);
