// 000 Figs. 4, 7 and 10 as q sweeps: the characteristic ratios (eq. 16) of the designed closed loops
// and the m-IPD parameters.
//  Fig. 4 (IP, eq. 23: K_i* = 1/4, K_p* = 5/(4√2)): γ_1 = 2.5, γ_2 = 2 for every q; only γ_3 depends
//         on q (eq. 20): γ_3 = K_p*²/(q(1 + K_i*)) = 0.625/q, below 2 above q = 0.3125 — so
//         γ_i > 2 for all i needs q < 1/3 (eq. 22).
//  Fig. 7 (m-IP, eq. 41): γ_1 = 2.5, γ_2 = 2; "γ_3 ... becomes smaller than 2 when q is larger than
//         0.372"; γ_4 = q/(T_d*(T_d* + K_p*)) (eq. 27) grows linearly in q.
//  Fig. 10 (m-IPD, γ = 2.5, 2, 2, 2): real designs exist for q ≥ 1/4; K_d* < 0 ("positive feedback
//         of the D control signal") for every q above ≈ 0.376, in particular where the m-IPD is
//         needed (q > 0.6).

let qs = linspace(0.05, 0.95, 91);
let g1 = []; let g2 = []; let g3 = [];
let m1 = []; let m2 = []; let m3 = []; let m4 = [];
let q3_cross = (); let q7_cross = ();
for q in qs {
    let gi = design_ip(q);
    let r = char_ratios("IP", q, gi);
    g1.push(r[0]); g2.push(r[1]); g3.push(r[2]);
    if q3_cross == () && r[2] < 2.0 { q3_cross = q; }
    let gm = design_mip(q);
    let rm = char_ratios("MIP", q, gm);
    m1.push(rm[0]); m2.push(rm[1]); m3.push(rm[2]); m4.push(rm[3]);
    if q7_cross == () && rm[2] < 2.0 { q7_cross = q; }
}
let f = figure("fig04_ip_ratios", "IP characteristic ratios vs q (000 Fig. 4, design eq. 23)");
f.xy(qs, g1, "gamma_1"); f.xy(qs, g2, "gamma_2"); f.xy(qs, g3, "gamma_3");
f.labels("inertia ratio q [-]", "characteristic ratio [-]");
f.save();
let f = figure("fig07_mip_ratios", "m-IP characteristic ratios vs q (000 Fig. 7, design eq. 41)");
f.xy(qs, m1, "gamma_1"); f.xy(qs, m2, "gamma_2"); f.xy(qs, m3, "gamma_3"); f.xy(qs, m4, "gamma_4");
f.labels("inertia ratio q [-]", "characteristic ratio [-]");
f.save();
write_csv("ratios_ip_mip", ["q", "ip_g1", "ip_g2", "ip_g3", "mip_g1", "mip_g2", "mip_g3", "mip_g4"],
          [qs, g1, g2, g3, m1, m2, m3, m4]);

// Fig. 4: γ_1, γ_2 independent of q; γ_3 = 0.625/q crosses 2 at q = 0.3125 (first grid point 0.32).
assert_near("Fig. 4 IP: γ_1 = 2.5 at every q (max deviation)", g1.reduce(|a, v| max(a, (v - 2.5).abs()), 0.0), 0.0, 1e-9);
assert_near("Fig. 4 IP: γ_2 = 2 at every q (max deviation)", g2.reduce(|a, v| max(a, (v - 2.0).abs()), 0.0), 0.0, 1e-9);
assert_near("Fig. 4 IP: γ_3 · q = 0.625 at q = 0.05", g3[0] * qs[0], 0.625, 1e-9);
assert_between("Fig. 4 IP: γ_3 falls below 2 at q [-]", q3_cross, 0.3125, 0.3125 + 0.01);
assert_lt("Fig. 4 IP: γ_3 < 2 from there (below 1/3, eq. 22)", q3_cross, 1.0 / 3.0);
metric("ip_gamma3_below_2_at_q", q3_cross, "");
// Fig. 7: γ_3 < 2 above q = 0.372 (printed); analytic (T_d* + K_p*)²/(2(1 + K_i*)) = 0.3721.
assert_between("Fig. 7 m-IP: γ_3 falls below 2 at q [-] (printed 0.372)", q7_cross, 0.372, 0.372 + 0.01);
assert_near("Fig. 7 m-IP: γ_1 = 2.5 at q = 0.5", m1[45], 2.5, 1e-9);
assert_near("Fig. 7 m-IP: γ_2 = 2 at q = 0.5", m2[45], 2.0, 1e-9);
assert_gt("Fig. 7 m-IP: γ_4 grows with q (γ_4(0.95)/γ_4(0.05) = 19)", m4[90] / m4[0], 18.9);
metric("mip_gamma3_below_2_at_q", q7_cross, "");

// Fig. 10: m-IPD parameters for q in [0.26, 0.95].
let qd = linspace(0.26, 0.95, 70);
let kp = []; let ki = []; let kd = []; let td = [];
let kd_zero = ();
let dev = 0.0;
for q in qd {
    let g = design_mipd(q);
    kp.push(g.kp); ki.push(g.ki); kd.push(g.kd); td.push(g.td);
    if kd_zero == () && g.kd < 0.0 { kd_zero = q; }
    let r = char_ratios("MIPD", q, g);
    dev = max(dev, max((r[0] - 2.5).abs(), max((r[1] - 2.0).abs(), max((r[2] - 2.0).abs(), (r[3] - 2.0).abs()))));
}
assert_lt("Fig. 10 m-IPD: max |γ − (2.5, 2, 2, 2)| over the sweep", dev, 1e-6);
let f = figure("fig10_mipd_params", "m-IPD parameters vs q (000 Fig. 10)");
f.xy(qd, kp, "Kp*"); f.xy(qd, ki, "Ki*"); f.xy(qd, kd, "Kd*"); f.xy(qd, td, "Td*");
f.labels("inertia ratio q [-]", "normalized gain [-]");
f.save();
write_csv("mipd_params", ["q", "kp", "ki", "kd", "td"], [qd, kp, ki, kd, td]);
metric("mipd_kd_negative_from_q", kd_zero, "");
// Closed form (docs/reproduction.md): K_d* = 0 at q = 0.3760.
assert_between("Fig. 10: K_d* turns negative at q [-]", kd_zero, 0.376, 0.376 + 0.011);
let kd_max_above_06 = -1.0e9;
for i in 0..qd.len() { if qd[i] >= 0.6 && kd[i] > kd_max_above_06 { kd_max_above_06 = kd[i]; } }
assert_lt("Fig. 10: K_d* < 0 for all q >= 0.6 (max)", kd_max_above_06, 0.0);
