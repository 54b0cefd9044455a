//! Assembly of the paper-000 torsion test bench in a [`SystemBuilder`].
//!
//! [`add_bench`] adds the bench's mechanics — from a
//! [`BenchParams`] (000 Tables II–III, eqs. 47–48, everything referred to the
//! motor side, see [`torsion_blocks::plant::bench`]) — as named instances and
//! connections, and returns the [`BenchPorts`]: the paths of the motor-torque
//! input and of the speed, angle and shaft-torque outputs, which are the same
//! *roles* in both layouts. [`bench_wiring`] gives the same assembly as data
//! ([`BenchWiring`]: parts, connections, ports, with the instance names of a
//! [`BenchNames`]) for a description that instantiates it again per run (the
//! rhai `bench_system`); [`add_bench`] replays it once into a builder.
//!
//! # Layouts
//! [`Layout::TwoMass`] — one `TwoMass` instance named `{name}` (exact ZOH, ideal
//! model: `b = bm = bl = 0`, zero initial state):
//!
//! ```text
//!   tau_m ─► {name} (TwoMass: Jm = Jm0 + j_drive, Jl, Ks = ks) ─► w_m, phi_m, w_l, phi_l, tau_s
//! ```
//!
//! [`Layout::Split`] — the gear backlash of 000 Fig. 12 between the servomotor
//! rotor and the geared drive side (five instances, all at rest at `t0`):
//!
//! ```text
//!   {name}_rotor  Inertia  J = Jm0                 tau1 ◄─ motor torque, tau2 ◄─ mesh.tau_a
//!   {name}_mesh   Backlash alpha, Km, cm, pd       (phi_a, w_a) ◄─ rotor, (phi_b, w_b) ◄─ drive
//!   {name}_drive  Inertia  J = (Jm1 + m Jm2)/Ng²   tau1 ◄─ mesh.tau_b, tau2 ◄─ shaft.tau_a
//!   {name}_shaft  Shaft    Ks = ks, b = 0          (phi_a, w_a) ◄─ drive, (phi_b, w_b) ◄─ load
//!   {name}_load   Inertia  J = jl                  tau1 ◄─ shaft.tau_b, tau2 ◄─ load torque
//! ```
//!
//! The free inputs `rotor.tau3`, `drive.tau3`, `load.tau3` are left for
//! friction blocks (`Friction.tau` → `*.tau3`); viscous damping can be set
//! afterwards on the builder, e.g. `b.set("bench_shaft.b", 1e-3)`.
//!
//! # Ports (same roles in both layouts)
//!
//! | field   | TwoMass          | Split                | unit  | meaning |
//! |---------|------------------|----------------------|-------|---------|
//! | `tau_m` | `{name}.tau_m`   | `{name}_rotor.tau1`  | N.m   | input: motor torque, positive accelerates the motor |
//! | `tau_l` | `{name}.tau_l`   | `{name}_load.tau2`   | N.m   | input: load torque, positive accelerates the load (start 0) |
//! | `w_m`   | `{name}.w_m`     | `{name}_rotor.w`     | rad/s | motor (rotor) speed: where the motor encoder sits |
//! | `phi_m` | `{name}.phi_m`   | `{name}_rotor.phi`   | rad   | motor (rotor) angle |
//! | `w_l`   | `{name}.w_l`     | `{name}_load.w`      | rad/s | load speed, referred to the motor side (physical = `w_l/Ng`) |
//! | `phi_l` | `{name}.phi_l`   | `{name}_load.phi`    | rad   | load angle, referred |
//! | `tau_s` | `{name}.tau_s`   | `{name}_shaft.tau`   | N.m   | shaft torque (referred), positive when the drive side leads |
//! | `mesh`  | `None`           | `{name}_mesh`        |       | the Backlash instance (`tau`, `delta`, `contact` outputs) |
//!
//! All outputs are state-only except the split layout's `tau_s` (a
//! feedthrough output of the memoryless `Shaft`, final once the inertias'
//! states are), so a controller may close the loop on any of them without an
//! algebraic loop. Load-side quantities are referred to the motor side: the
//! load encoder of the bench sees `phi_l/Ng`.
//!
//! # Accuracy
//! `TwoMass` is exact for a torque held over each base step. The split layout
//! is a co-simulated chain: explicit, first order in the base step (see
//! [`torsion_blocks::mech::inertia`]); the suggested mesh (`Km = 100 ks`,
//! `ζ_g = 0.1`, [`Mesh::suggested`]) has the mode `ω_g ≈ 335–366 rad/s` and
//! needs `ω_g h < 4 ζ_g = 0.4`, i.e. `h` well below 1 ms: use a base step of
//! 0.1 ms or less (measured in this module's tests: with `alpha = 0` the split
//! layout approaches the three-mass chain rotor–mesh–drive–shaft–load at first
//! order in `h`, and that chain differs from the `TwoMass` response of the same
//! `jm = Jm0 + j_drive` by `O(ks/Km)`).

use torsion_blocks::instantiate;
pub use torsion_blocks::plant::{BenchParams, SplitLayout};
use torsion_blocks::Args;
use torsion_master::{Error, SystemBuilder};

/// Which model of the bench's mechanics [`add_bench`] assembles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Layout {
    /// One monolithic `TwoMass` instance `{name}`.
    TwoMass,
    /// Rotor `Inertia` — `Backlash` — drive-side `Inertia` — `Shaft` — load `Inertia`.
    Split(Mesh),
}

/// Gear mesh of the split layout, referred to the motor side (parameters of `Backlash`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mesh {
    /// Backlash half-gap `alpha` (rad, motor side; a gap measured on the gear
    /// output side is `Ng` times smaller), `≥ 0`.
    pub alpha: f64,
    /// Mesh stiffness `Km` (N.m/rad), `> 0`.
    pub km: f64,
    /// Mesh damping `cm` when fully engaged (N.m.s/rad), `≥ 0`.
    pub cm: f64,
    /// Penetration over which the damping ramps in, `pd` (rad), `> 0`.
    pub pd: f64,
}

/// `Backlash.pd` default (rad).
pub const DEFAULT_PD: f64 = 1e-4;

impl Mesh {
    /// The suggested mesh of [`BenchParams::split_layout`]: `Km = 100 ks`,
    /// `cm = 2·0.1·ω_g·J_g`, `pd = 1e-4 rad`, with half-gap `alpha` (rad).
    pub fn suggested(p: &BenchParams, alpha: f64) -> Self {
        let s = p.split_layout();
        Mesh { alpha, km: s.km, cm: s.cm, pd: DEFAULT_PD }
    }
}

/// Paths (`instance.variable`) of a bench added by [`add_bench`]; see the module table.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchPorts {
    /// Names of the instances added, in insertion order.
    pub instances: Vec<String>,
    /// Input: motor torque (N.m).
    pub tau_m: String,
    /// Input: load torque (N.m), start value 0.
    pub tau_l: String,
    /// Output: motor speed (rad/s).
    pub w_m: String,
    /// Output: motor angle (rad).
    pub phi_m: String,
    /// Output: load speed, referred to the motor side (rad/s).
    pub w_l: String,
    /// Output: load angle, referred to the motor side (rad).
    pub phi_l: String,
    /// Output: shaft torque, referred to the motor side (N.m).
    pub tau_s: String,
    /// Split layout: name of the `Backlash` instance.
    pub mesh: Option<String>,
}

impl BenchPorts {
    /// The five outputs as `(alias, path)`, aliases `w_m, w_l, phi_m, phi_l, tau_s`
    /// (e.g. for `Recorder::record(path, alias)`).
    pub fn outputs(&self) -> [(&'static str, &str); 5] {
        [
            ("w_m", self.w_m.as_str()),
            ("w_l", self.w_l.as_str()),
            ("phi_m", self.phi_m.as_str()),
            ("phi_l", self.phi_l.as_str()),
            ("tau_s", self.tau_s.as_str()),
        ]
    }
}

/// Instance names of a bench assembly, one per role of the module table.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchNames {
    /// [`Layout::TwoMass`]: the `TwoMass` instance.
    pub two_mass: String,
    /// [`Layout::Split`]: the rotor `Inertia`.
    pub rotor: String,
    /// [`Layout::Split`]: the gear `Backlash`.
    pub mesh: String,
    /// [`Layout::Split`]: the drive-side `Inertia`.
    pub drive: String,
    /// [`Layout::Split`]: the `Shaft`.
    pub shaft: String,
    /// [`Layout::Split`]: the load `Inertia`.
    pub load: String,
}

impl BenchNames {
    /// The names [`add_bench`] uses: `{name}` for `TwoMass`, `{name}_rotor`,
    /// `{name}_mesh`, `{name}_drive`, `{name}_shaft`, `{name}_load` for the split layout.
    pub fn prefixed(name: &str) -> Self {
        let part = |p: &str| format!("{name}_{p}");
        BenchNames {
            two_mass: name.to_string(),
            rotor: part("rotor"),
            mesh: part("mesh"),
            drive: part("drive"),
            shaft: part("shaft"),
            load: part("load"),
        }
    }
}

/// One instance of a bench assembly as data: what `torsion_blocks::instantiate` takes
/// (no structural arguments).
#[derive(Debug, Clone, PartialEq)]
pub struct BenchPart {
    /// Instance name, e.g. `plant` or `bench_rotor`.
    pub name: String,
    /// Block kind: `TwoMass`, `Inertia`, `Backlash` or `Shaft`.
    pub kind: &'static str,
    /// Parameters by name, in order.
    pub params: Vec<(&'static str, f64)>,
}

/// A bench assembly as data — the instances (in insertion order), the connections
/// `(src, dst)` and the ports — so that a description can replay it, e.g. into a
/// fresh [`SystemBuilder`] for every run. [`add_bench`] is this replayed once.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchWiring {
    /// The instances, in insertion order.
    pub parts: Vec<BenchPart>,
    /// Connections `(src, dst)` as `instance.variable` paths, output to input.
    pub connections: Vec<(String, String)>,
    /// The paths of the bench's roles.
    pub ports: BenchPorts,
}

/// The bench `p` as `layout`, with instance names `names` (see the module doc
/// for blocks, parameters and wiring). Nothing is checked here: instantiating
/// the parts checks the parameters (the mesh of a [`Layout::Split`]).
pub fn bench_wiring(p: &BenchParams, layout: Layout, names: &BenchNames) -> BenchWiring {
    let path = |i: &str, v: &str| format!("{i}.{v}");
    let part = |name: &str, kind, params| BenchPart { name: name.to_string(), kind, params };
    match layout {
        Layout::TwoMass => {
            let n = names.two_mass.as_str();
            BenchWiring {
                parts: vec![part(n, "TwoMass", p.two_mass_params())],
                connections: vec![],
                ports: BenchPorts {
                    instances: vec![n.to_string()],
                    tau_m: path(n, "tau_m"),
                    tau_l: path(n, "tau_l"),
                    w_m: path(n, "w_m"),
                    phi_m: path(n, "phi_m"),
                    w_l: path(n, "w_l"),
                    phi_l: path(n, "phi_l"),
                    tau_s: path(n, "tau_s"),
                    mesh: None,
                },
            }
        }
        Layout::Split(mesh) => {
            let s = p.split_layout();
            let BenchNames { rotor, mesh: mesh_i, drive, shaft, load, .. } = names;
            let parts = vec![
                part(rotor, "Inertia", vec![("J", s.j_rotor)]),
                part(
                    mesh_i,
                    "Backlash",
                    vec![("alpha", mesh.alpha), ("Km", mesh.km), ("cm", mesh.cm), ("pd", mesh.pd)],
                ),
                part(drive, "Inertia", vec![("J", s.j_drive)]),
                part(shaft, "Shaft", vec![("Ks", s.ks), ("b", 0.0)]),
                part(load, "Inertia", vec![("J", s.j_load)]),
            ];
            let mut connections = couple(rotor, mesh_i, drive);
            connections.extend(couple(drive, shaft, load));
            BenchWiring {
                parts,
                connections,
                ports: BenchPorts {
                    instances: vec![rotor.clone(), mesh_i.clone(), drive.clone(), shaft.clone(), load.clone()],
                    tau_m: path(rotor, "tau1"),
                    tau_l: path(load, "tau2"),
                    w_m: path(rotor, "w"),
                    phi_m: path(rotor, "phi"),
                    w_l: path(load, "w"),
                    phi_l: path(load, "phi"),
                    tau_s: path(shaft, "tau"),
                    mesh: Some(mesh_i.clone()),
                },
            }
        }
    }
}

/// Add the bench `p` as `layout` to `b` under `name` (a valid instance name,
/// used as is for `TwoMass` and as the prefix `{name}_` for the split
/// instances, [`BenchNames::prefixed`]); [`bench_wiring`] replayed into `b`.
/// Errors: a bad or duplicate instance name, a mesh parameter out
/// of range (naming the `Backlash` instance, variable, value and range).
pub fn add_bench(b: &mut SystemBuilder, name: &str, p: &BenchParams, layout: Layout) -> Result<BenchPorts, Error> {
    let w = bench_wiring(p, layout, &BenchNames::prefixed(name));
    w.add_to(b)?;
    Ok(w.ports)
}

impl BenchWiring {
    /// Instantiate every part (a bad parameter fails before anything is added),
    /// add them to `b` in order, then make the connections. A failing add or
    /// connect (e.g. a name already in `b`) leaves `b` partly filled: drop it.
    pub fn add_to(&self, b: &mut SystemBuilder) -> Result<(), Error> {
        let args = Args::new();
        let insts =
            self.parts.iter().map(|q| instantiate(&q.name, q.kind, &args, &q.params)).collect::<Result<Vec<_>, _>>()?;
        for inst in insts {
            b.add(inst)?;
        }
        for (src, dst) in &self.connections {
            b.connect(src, dst)?;
        }
        Ok(())
    }
}

/// The connections of the two-port `link` (Shaft or Backlash) between inertias `a` and `bb`:
/// angles and speeds in, `tau_a` onto the first free torque input of `a`
/// (`tau2` for a driven body, which already has `tau1`), `tau_b` onto `bb.tau1`.
fn couple(a: &str, link: &str, bb: &str) -> Vec<(String, String)> {
    let p = |i: &str, v: &str| format!("{i}.{v}");
    let mut c = Vec::with_capacity(6);
    for (side, body) in [("a", a), ("b", bb)] {
        c.push((p(body, "phi"), p(link, &format!("phi_{side}"))));
        c.push((p(body, "w"), p(link, &format!("w_{side}"))));
    }
    c.push((p(link, "tau_a"), p(a, "tau2")));
    c.push((p(link, "tau_b"), p(bb, "tau1")));
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use torsion_master::{Recorder, System};

    /// Motor torque step `tau` from `t = 0`, run to `t_end`, return the samples of
    /// `(w_m, w_l, tau_s)` every `dt` (s).
    fn response(p: &BenchParams, layout: Layout, h: f64, tau: f64, t_end: f64, dt: f64) -> Vec<[f64; 3]> {
        let mut b = SystemBuilder::new();
        let ports = add_bench(&mut b, "bench", p, layout).unwrap();
        b.set(&ports.tau_m, tau).unwrap();
        let every = (dt / h).round() as u64;
        let rec = b.observe(
            Recorder::new().every(every).record(&ports.w_m, "w_m").record(&ports.w_l, "w_l").record(&ports.tau_s, "ts"),
        );
        let mut sys: System = b.build(h, 0.0).unwrap();
        sys.run_until(t_end).unwrap();
        let r = sys.observer(rec).unwrap();
        let (a, bb, c) = (r.series("w_m").unwrap(), r.series("w_l").unwrap(), r.series("ts").unwrap());
        (0..a.len()).map(|i| [a[i], bb[i], c[i]]).collect()
    }

    /// Per channel: max over samples of |x − y|, scaled by the reference's max |y|.
    fn channels(x: &[[f64; 3]], y: &[[f64; 3]]) -> [f64; 3] {
        assert_eq!(x.len(), y.len());
        [0, 1, 2].map(|c| {
            let scale = y.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
            x.iter().zip(y).map(|(a, b)| (a[c] - b[c]).abs()).fold(0.0, f64::max) / scale
        })
    }

    #[test]
    fn ports_name_the_same_roles_in_both_layouts() {
        let p = BenchParams::paper(0, 5).unwrap();
        let mut b = SystemBuilder::new();
        let two = add_bench(&mut b, "tm", &p, Layout::TwoMass).unwrap();
        let split = add_bench(&mut b, "sp", &p, Layout::Split(Mesh::suggested(&p, 1e-3))).unwrap();
        assert_eq!((two.tau_m.as_str(), two.w_l.as_str(), two.mesh.as_deref()), ("tm.tau_m", "tm.w_l", None));
        assert_eq!(split.instances, ["sp_rotor", "sp_mesh", "sp_drive", "sp_shaft", "sp_load"]);
        assert_eq!((split.tau_m.as_str(), split.tau_s.as_str()), ("sp_rotor.tau1", "sp_shaft.tau"));
        let sys = b.build(1e-4, 0.0).unwrap();
        assert_eq!(sys.connections().len(), 12, "two links x (4 state inputs + 2 torques)");
        assert_eq!(sys.get("sp_mesh.alpha").unwrap(), 1e-3);
        assert_eq!(sys.get("sp_drive.J").unwrap() + sys.get("sp_rotor.J").unwrap(), p.jm);
        assert_eq!(sys.get("tm.Jm").unwrap(), p.jm);
        for (_, path) in two.outputs().into_iter().chain(split.outputs()) {
            assert_eq!(sys.get(path).unwrap(), 0.0, "{path} at rest");
        }
        // a duplicate name and a bad mesh parameter are named
        let mut b = SystemBuilder::new();
        add_bench(&mut b, "x", &p, Layout::TwoMass).unwrap();
        assert!(matches!(add_bench(&mut b, "x", &p, Layout::TwoMass), Err(Error::DuplicateInstance { .. })));
        let bad = Mesh { alpha: -1e-3, ..Mesh::suggested(&p, 0.0) };
        let e = add_bench(&mut b, "y", &p, Layout::Split(bad)).unwrap_err().to_string();
        assert!(e.contains("y_mesh") && e.contains("alpha = -0.001") && e.contains("[0, inf)"), "{e}");
    }

    #[test]
    fn the_wiring_as_data_uses_the_given_names_and_replays_as_add_bench() {
        let p = BenchParams::paper(2, 0).unwrap();
        let names = BenchNames {
            two_mass: "plant".into(),
            rotor: "r".into(),
            mesh: "gear".into(),
            drive: "d".into(),
            shaft: "s".into(),
            load: "l".into(),
        };
        let w = bench_wiring(&p, Layout::Split(Mesh::suggested(&p, 0.02)), &names);
        let parts: Vec<(&str, &str)> = w.parts.iter().map(|q| (q.name.as_str(), q.kind)).collect();
        assert_eq!(parts, [("r", "Inertia"), ("gear", "Backlash"), ("d", "Inertia"), ("s", "Shaft"), ("l", "Inertia")]);
        assert_eq!(w.ports.instances, ["r", "gear", "d", "s", "l"]);
        assert_eq!(
            (w.ports.tau_m.as_str(), w.ports.tau_l.as_str(), w.ports.mesh.as_deref()),
            ("r.tau1", "l.tau2", Some("gear"))
        );
        // every connection joins two of the parts, and the replay builds (no input left open
        // but the motor and load torques, which have start values)
        let inst = |path: &str| path.split_once('.').unwrap().0.to_string();
        assert!(w
            .connections
            .iter()
            .all(|(a, b)| w.ports.instances.contains(&inst(a)) && w.ports.instances.contains(&inst(b))));
        let mut b = SystemBuilder::new();
        w.add_to(&mut b).unwrap();
        let sys = b.build(1e-4, 0.0).unwrap();
        assert_eq!(sys.connections().len(), 12);
        assert_eq!(sys.get("gear.alpha").unwrap(), 0.02);
        // the two-mass layout: one part, no connections, the full ideal parameter set
        let w = bench_wiring(&p, Layout::TwoMass, &names);
        assert_eq!((w.parts.len(), w.connections.len(), w.ports.w_l.as_str()), (1, 0, "plant.w_l"));
        assert_eq!(w.parts[0].params, p.two_mass_params());
    }

    #[test]
    fn a_torque_step_accelerates_both_layouts_at_tau_over_total_inertia() {
        // DC behaviour (001 eq. 3, pole at s = 0): without friction the mean
        // acceleration of every body is τ/(jm + jl) in both layouts.
        let p = BenchParams::paper(0, 5).unwrap();
        let (tau, t_end) = (0.1, 2.0);
        for layout in [Layout::TwoMass, Layout::Split(Mesh::suggested(&p, 0.0))] {
            let r = response(&p, layout, 1e-4, tau, t_end, 1e-3);
            // the load speed averaged over the last resonance period tracks the rigid ramp
            let n = (2.0 * std::f64::consts::PI / p.wr / 1e-3).round() as usize;
            let tail = &r[r.len() - n..];
            let mean_wl = tail.iter().map(|x| x[1]).sum::<f64>() / n as f64;
            let t_mid = t_end - (n as f64 - 1.0) * 1e-3 / 2.0;
            let ramp = tau / (p.jm + p.jl) * t_mid;
            assert!((mean_wl - ramp).abs() < 0.02 * ramp, "{layout:?}: {mean_wl} vs {ramp}");
        }
    }

    #[test]
    fn split_layout_without_gap_converges_to_the_two_mass_response() {
        // Backlash gap 0: the split layout is the three-mass chain rotor–mesh–drive–shaft–load.
        // (1) its co-simulation error against that chain (NMassChain, exact ZOH) is first order
        //     in the base step, in every channel (w_m, w_l, tau_s);
        // (2) the chain differs from TwoMass (jm = Jm0 + j_drive) by O(ks/Km) in the load speed
        //     and shaft torque, and by O((ks/Km)^½) in the rotor speed, which carries the mesh
        //     mode ω_g ∝ √Km excited by the torque step (amplitude ∝ τ/(J ω_g));
        // (3) so the split layout with the suggested mesh (Km = 100 ks) at h = 10 µs is the
        //     TwoMass response to 0.05 % (load speed), 0.5 % (shaft torque), 2 % (rotor speed).
        let p = BenchParams::paper(0, 5).unwrap();
        let (tau, t_end, dt) = (0.1, 1.0, 1e-3);
        let two = response(&p, Layout::TwoMass, 1e-4, tau, t_end, dt);
        // pd → 0: the engaged mesh is the chain's linear spring–damper from first touch
        let mesh = Mesh { pd: 1e-12, ..Mesh::suggested(&p, 0.0) };
        let chain = chain_response(&p, &mesh, tau, t_end, dt);
        let errs: Vec<[f64; 3]> = [4e-5, 2e-5, 1e-5]
            .iter()
            .map(|&h| channels(&response(&p, Layout::Split(mesh), h, tau, t_end, dt), &chain))
            .collect();
        for w in errs.windows(2) {
            for (c, (coarse, fine)) in w[0].iter().zip(&w[1]).enumerate() {
                let order = (coarse / fine).log2();
                assert!((0.85..1.15).contains(&order), "channel {c}: observed order {order:.3} (errors {errs:?})");
            }
        }
        assert!(errs[2].iter().all(|&e| e < 1e-3), "split vs chain at h = 1e-5: {:?}", errs[2]);

        let floor = channels(&chain, &two);
        let stiff = Mesh { km: 10.0 * mesh.km, cm: 10f64.sqrt() * mesh.cm, ..mesh };
        let floor_stiff = channels(&chain_response(&p, &stiff, tau, t_end, dt), &two);
        let ratio = [0, 1, 2].map(|c| floor[c] / floor_stiff[c]);
        assert!((2.5..5.0).contains(&ratio[0]), "w_m: Km x10 -> {ratio:?} ({floor:?} / {floor_stiff:?})");
        assert!((9.0..11.0).contains(&ratio[1]) && (9.0..11.0).contains(&ratio[2]), "w_l, tau_s: {ratio:?}");

        let split = channels(&response(&p, Layout::Split(Mesh::suggested(&p, 0.0)), 1e-5, tau, t_end, dt), &two);
        eprintln!(
            "split vs chain {errs:?}; chain vs TwoMass {floor:?}, Km x10 {floor_stiff:?}; split vs TwoMass {split:?}"
        );
        assert!(split[0] < 0.02 && split[1] < 5e-4 && split[2] < 5e-3, "split vs TwoMass at h = 1e-5: {split:?}");
    }

    /// Exact (ZOH) response of the three-mass chain rotor–(Km, cm)–drive–(ks, 0)–load.
    fn chain_response(p: &BenchParams, m: &Mesh, tau: f64, t_end: f64, dt: f64) -> Vec<[f64; 3]> {
        let s = p.split_layout();
        let mut args = Args::new();
        args.insert("n".into(), torsion_blocks::Arg::Num(3.0));
        let mut b = SystemBuilder::new();
        let params = [
            ("J1", s.j_rotor),
            ("J2", s.j_drive),
            ("J3", s.j_load),
            ("K1", m.km),
            ("b1", m.cm),
            ("K2", s.ks),
            ("b2", 0.0),
            ("tau_m", tau),
        ];
        b.add(instantiate("c", "NMassChain", &args, &params).unwrap()).unwrap();
        let rec = b.observe(Recorder::new().record("c.w1", "w_m").record("c.w3", "w_l").record("c.tau_s2", "ts"));
        let mut sys = b.build(dt, 0.0).unwrap();
        sys.run_until(t_end).unwrap();
        let r = sys.observer(rec).unwrap();
        let (a, bb, c) = (r.series("w_m").unwrap(), r.series("w_l").unwrap(), r.series("ts").unwrap());
        (0..a.len()).map(|i| [a[i], bb[i], c[i]]).collect()
    }
}
