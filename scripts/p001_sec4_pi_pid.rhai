// Paper 001 Sec. 4 (Goubej, Schlegel): the slow normalized plant r = 3, ξ_z = 0.005 (eq. 10; the
// two-mass system of eq. 11: I_m = 1, I_l = k = r² − 1 = 8, b = 2 ξ_z (r² − 1) = 0.08), PI by partial
// pole placement with ξ* = 1, then the PID with K_d = 2, τ = 0.125, and the setpoint and
// disturbance responses of Fig. 6 with the J1 numbers.
//  Printed: admissible ω* ∈ (0, 0.65]; J1 = 1.12 rad/s at ω* = 0.65 with K_p = 6.41, K_i = 1.37;
//  PID: r̄ = 1.9, ω* = 1, K_p = 9.89, K_i = 2.94, J1 = 1.44 rad/s, "at the cost of higher
//  amplification of the measurement noise"; the overshoot could be reduced by w_p, w_d.
// J1 with the 1DoF weights w_p = w_d = 1 (the only reading that reproduces 1.12, see
// docs/papers.md) and peak limit M_T = 2 (the PID's peak 1.53 exceeds √2).
// Fig. 6 in simulation: sampled PI2DoF / PID2DoF (Tustin, Ts = 1 ms of normalized time) on the
// TwoMass block, unit speed step at t = 1, load torque step −1 at t = 21.

let r = 3.0; let xz = 0.005; let xs = 1.0; let m_t = 2.0;

// --- design numbers
let pi = pi_place(r, xz, xs, 0.65);
metric("pi_kp", pi.kp); metric("pi_ki", pi.ki);
assert_near("PI at ω* = 0.65: K_p (printed 6.41)", pi.kp, 6.41, 0.01);
assert_near("PI at ω* = 0.65: K_i (printed 1.37)", pi.ki, 1.37, 0.01);
let j_pi = j1(r, xz, pi.kp, pi.ki, 0.0, 0.0, 1.0, 0.0, m_t);
metric("pi_J1", j_pi.j1, "rad/s");
assert_near("PI J1 at ω* = 0.65 [rad/s] (printed 1.12)", j_pi.j1, 1.12, 0.005);
let best = j1_argmax(r, xz, xs, 1.0, m_t);
metric("pi_J1_argmax_w", best.w_star);
assert_between("PI: the J1 maximizer ω* (printed 0.65)", best.w_star, 0.62, 0.70);
assert_near("PI: max J1 [rad/s] (printed 1.12)", best.j1, 1.12, 0.005);
let wm = omega_max(r, xz, xs);
metric("pi_w_max", wm.w_max);
assert_gt("PI: ω* = 0.65 lies in the stabilizing range (0, ω*_max)", wm.w_max, 0.65);

let rbar = sqrt((r * r - 1.0) / (2.0 + 1.0) + 1.0);
assert_near("PID K_d = 2: shifted resonance ratio r̄ (printed 1.9)", rbar, 1.9, 0.02);
let pid = pid_place(r, xz, xs, 1.0, 2.0, 0.125);
metric("pid_kp", pid.kp); metric("pid_ki", pid.ki);
assert_near("PID at ω* = 1: K_p (printed 9.89; exact shifted design 9.94)", pid.kp, 9.89, 0.06);
assert_near("PID at ω* = 1: K_i (printed 2.94; exact 2.96)", pid.ki, 2.94, 0.03);
let j_pid = j1(r, xz, pid.kp, pid.ki, pid.kd, pid.tau, 1.0, 1.0, m_t);
metric("pid_J1", j_pid.j1, "rad/s");
assert_near("PID J1 [rad/s] (printed 1.44)", j_pid.j1, 1.44, 0.005);
assert_gt("PID J1 exceeds PI J1 by > 0.25 rad/s (1.44 vs 1.12)", j_pid.j1 - j_pi.j1, 0.25);

// --- Fig. 6: setpoint and disturbance responses (block simulation)
fn loop_run(kind, g, name) {
    let sys = system(1e-3);
    sys.add("ref", "Step", #{ t_step: 1.0, amplitude: 1.0 });
    sys.add("dist", "Step", #{ t_step: 21.0, amplitude: -1.0 });
    sys.add("plant", "TwoMass", #{ Jm: 1.0, Jl: 8.0, Ks: 8.0, b: 0.08 });
    let p = #{ Ts: 1e-3, method: 0, Kp: g.kp, Ki: g.ki, wp: 1.0 };
    if kind == "PID2DoF" { p.Kd = g.kd; p.tau = g.tau; p.wd = 1.0; }
    sys.add("ctrl", kind, p);
    sys.connect("ref.y", "ctrl.r");
    sys.connect("plant.w_m", "ctrl.y");
    sys.connect("ctrl.u", "plant.tau_m");
    sys.connect("dist.y", "plant.tau_l");
    sys.record("ref.y", "w_ref");
    sys.record("plant.w_m", "w_m");
    sys.record("plant.w_l", "w_l");
    sys.record("ctrl.u", "tau");
    sys.every(10);
    sys.run(41.0, name)
}
fn resp(run) {
    let sp = step_info(run["w_l"].window(0.0, 21.0), #{ t_step: 1.0, final: 1.0, y0: 0.0 });
    let d = run["w_l"].window(21.0, 41.0);
    let dev = 1.0 - d.min();
    let iae = mean(d.offset(-1.0).abs()) * 20.0;
    #{ os: sp.overshoot, rise: sp.rise_time, ts: sp.settling_time, dev: dev, iae: iae }
}
let r_pi = loop_run("PI2DoF", #{ kp: pi.kp, ki: pi.ki }, "fig6_pi");
let r_pid = loop_run("PID2DoF", pid, "fig6_pid");
let a = resp(r_pi);
let b = resp(r_pid);
for k in ["os", "rise", "ts", "dev", "iae"] {
    metric("pi_" + k, a[k]); metric("pid_" + k, b[k]);
}
let f = figure("fig6_responses", "PI and PID: load speed, setpoint step at t = 1, load torque step at t = 21 (001 Fig. 6)");
f.line(r_pi, "w_ref", "reference");
f.line(r_pi, "w_l", "load speed, PI");
f.line(r_pid, "w_l", "load speed, PID");
f.labels("normalized time [-]", "speed [-]");
f.save();

// The sampled loop is the continuous one of eq. 14 (exact response, loop_step) to < 1 % of the step.
let exact = loop_step(r, xz, pi.kp, pi.ki, 0.0, 0.0, 1.0, 0.0, "load", 20.0, 0.01);
let err = 0.0;
for i in 0..200 { let t = 0.1 * i; err = max(err, (r_pi["w_l"].at(t + 1.0) - exact.at(t)).abs()); }
assert_lt("Fig. 6 PI: block simulation vs exact P_l^cl step (max abs error)", err, 0.01);

// Measured (continuous check in docs/reproduction.md): rise 1.65 vs 1.32, settling 12.1 vs 7.3,
// disturbance peak 0.160 vs 0.140, disturbance IAE 0.854 vs 0.468.
assert_lt("Fig. 6: PID/PI load rise time (wider bandwidth)", b.rise / a.rise, 0.9);
assert_lt("Fig. 6: PID/PI load settling time", b.ts / a.ts, 0.8);
assert_lt("Fig. 6: PID/PI disturbance IAE of the load speed", b.iae / a.iae, 0.7);
assert_lt("Fig. 6: PID/PI peak load-speed drop under the load torque", b.dev / a.dev, 0.95);
// ... and the cost the paper names: a larger setpoint overshoot of the 1DoF PID (40.8 % vs 27.8 %)
assert_gt("Fig. 6: PID setpoint overshoot exceeds the PI's [%-points]", b.os - a.os, 5.0);
