//! The bench experiment's description: the bytes the master's tests use as their fixture, the
//! same system as the builder calls it stands for, and the options a controller does not have.

use torsion_blocks::plant::BenchParams;
use torsion_blocks::{instantiate, Args};
use torsion_design::{Controller, Gains};
use torsion_experiments::bench::{add_bench, Layout, Mesh};
use torsion_experiments::{Error, Experiment};
use torsion_master::{Coupling, Recorder, SystemBuilder};

fn ip_bench() -> Experiment {
    // 000 Fig. 13 loop at q = 0.2751; the gains are not the design's (any stable pair will do here)
    let gains = Gains { kp: 0.07244, ki: 0.21128, ..Gains::default() };
    Experiment::new(BenchParams::paper(0, 5).unwrap(), Controller::Ip, gains)
}

#[test]
fn the_master_fixtures_are_this_experiments_descriptions_byte_for_byte() {
    // harness/master's description and study tests read these files instead of building the
    // experiment (the master does not depend on this crate); they were written by the
    // experiment's `desc` before it moved here, so this also pins the move.
    let two_mass = ip_bench().desc().unwrap().to_json();
    assert_eq!(two_mass, include_str!("../../master/src/tests/ip_bench.json"));
    let mut x = ip_bench();
    x.layout = Layout::Split(Mesh::suggested(&x.params, 0.01));
    x.load_torque = 0.5;
    assert_eq!(x.desc().unwrap().to_json(), include_str!("../../master/src/tests/ip_bench_split.json"));
}

#[test]
fn a_description_builds_the_system_its_builder_calls_make() {
    // The IP bench desc against the same loop wired by hand through SystemBuilder and add_bench:
    // every recorded value bit for bit, both couplings and both layouts.
    for split in [false, true] {
        for coupling in [Coupling::GaussSeidel, Coupling::Jacobi] {
            let mut x = ip_bench();
            let p = x.params;
            if split {
                x.layout = Layout::Split(Mesh::suggested(&p, 0.01));
            }
            let mut d = x.desc().unwrap();
            d.coupling = coupling;
            let sim = d.simulate(0.5, |_| {}).unwrap();

            let mut b = SystemBuilder::new();
            b.coupling(coupling);
            let a = Args::new();
            b.add(instantiate("ref", "Step", &a, &[("amplitude", 10.0)]).unwrap()).unwrap();
            let c = [("Ts", p.ts), ("Kp", 0.07244), ("Ki", 0.21128), ("u_min", -3.84), ("u_max", 3.84)];
            b.add(instantiate("ctrl", "IP", &a, &c).unwrap()).unwrap();
            b.add(instantiate("enc", "Encoder", &a, &[("Ts", p.ts), ("ppr", 8000.0)]).unwrap()).unwrap();
            let ports = add_bench(&mut b, "plant", &p, x.layout).unwrap();
            // add_bench names the split parts plant_rotor, ...; the description uses rotor, ...
            let fix = |s: &str| if split { s.replacen("plant_", "", 1) } else { s.to_string() };
            b.connect("ref.y", "ctrl.r").unwrap();
            b.connect(&ports.phi_m, "enc.phi").unwrap();
            b.connect("enc.w", "ctrl.y").unwrap();
            b.connect("ctrl.u", &ports.tau_m).unwrap();
            let rec = b.observe(
                Recorder::new()
                    .record("ref.y", "w_ref")
                    .record(&ports.w_m, "w_m")
                    .record(&ports.w_l, "w_l")
                    .record("enc.w", "w_meas")
                    .record("ctrl.u_unsat", "tau_cmd")
                    .record("ctrl.u", "tau"),
            );
            let mut sys = b.build(x.h(), 0.0).unwrap();
            sys.run_until(0.5).unwrap();
            let r = sys.observer(rec).unwrap();
            assert_eq!(fix(&ports.w_l), d.recording.vars[2].path);
            assert_eq!(fix(&ports.tau_m), d.connections.iter().find(|c| c.from == "ctrl.u").unwrap().to);
            for alias in ["w_ref", "w_m", "w_l", "w_meas", "tau_cmd", "tau"] {
                let (a, b) = (sim.recorder.series(alias).unwrap(), r.series(alias).unwrap());
                assert_eq!(a.len(), b.len());
                let same = a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
                assert!(same, "split {split}, {coupling:?}: {alias} differs");
            }
            let wl = sim.recorder.series("w_l").unwrap();
            assert!(wl.iter().any(|&w| w > 5.0), "split {split}, {coupling:?}: the loop moves the load");
        }
    }
}

#[test]
fn bench_experiment_refuses_options_the_controller_does_not_have() {
    let mut x = ip_bench();
    x.gains.td = 0.1;
    assert!(matches!(x.desc(), Err(Error::BenchOption { option: "td", .. })));
    let mut x = ip_bench();
    (x.controller, x.gains.kd) = (Controller::Mip, 1e-3);
    assert!(matches!(x.desc(), Err(Error::BenchOption { option: "kd", controller, .. }) if controller == "MIP"));
    let mut x = ip_bench();
    x.limit = 0.0;
    assert!(matches!(x.desc(), Err(Error::BenchOption { option: "limit", value, .. }) if value == 0.0));
}
