//! SSP round trip and bad input (issue 12), no Python: export → import gives the same
//! description and runs bit-identical; export → import → export gives the same SSD; every bad
//! archive is one clear error naming the file and the element.

use std::io::Write;
use std::path::{Path, PathBuf};
use torsion_blocks::plant::BenchParams;
use torsion_design::Controller;
use torsion_experiments::Experiment;
use torsion_master::SystemDesc;
use torsion_ssp::{export, import, ExportOptions};

/// This test binary's own work folder next to it, emptied once per process: files a previous
/// run left there (written by an older torsion, or by a failed run) are not taken for a user's.
fn work() -> PathBuf {
    static W: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    W.get_or_init(|| {
        let d = std::env::current_exe().unwrap().parent().unwrap().join("ssp_roundtrip_work");
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    })
    .clone()
}

fn bench() -> SystemDesc {
    let b = BenchParams::new(0, 5, 4).unwrap();
    let g = torsion_experiments::design::cra(&b, Controller::Ip).unwrap().gains;
    let mut d = Experiment::new(b, Controller::Ip, g).desc().unwrap();
    d.title = Some("000 Fig. 13 IP bench".into());
    d
}

fn exported(name: &str) -> (SystemDesc, PathBuf, String) {
    let d = bench();
    let p = work().join(name);
    let e = export(&d, &p, &ExportOptions { stop_time: Some(1.0), ..Default::default() }).unwrap();
    (d, p, e.ssd)
}

#[test]
fn export_import_runs_bit_identical_and_reexports_the_same_ssd() {
    let (d, p, ssd) = exported("rt.ssp");
    let back = import(&p).unwrap();
    assert_eq!(back.instances, d.instances, "instances, kinds, args, parameters in order");
    assert_eq!(back.connections, d.connections);
    assert_eq!(back.recording, d.recording);
    assert_eq!(back.coupling, d.coupling);
    assert_eq!(back.base_step, d.base_step);
    assert_eq!(back.stop_time, Some(1.0));
    let a = d.simulate(1.0, |_| {}).unwrap().recorder;
    let b = back.simulate(1.0, |_| {}).unwrap().recorder;
    for r in &d.recording.vars {
        let (x, y) = (a.series(&r.alias).unwrap(), b.series(&r.alias).unwrap());
        assert!(x.iter().zip(y).all(|(u, v)| u.to_bits() == v.to_bits()), "{} bit-identical", r.alias);
    }
    let p2 = work().join("rt2.ssp");
    let e2 = export(&back, &p2, &ExportOptions::default()).unwrap();
    assert_eq!(e2.ssd, ssd, "export → import → export: the same SSD");
    // the same with the SSD parsed on its own
    let parsed = torsion_ssp::import_ssd(&ssd, "rt.ssd").unwrap();
    assert_eq!(parsed.to_xml(), ssd);
}

/// Rewrite the SSD of `src` with `f` into a new archive `name`.
fn with_ssd(src: &Path, name: &str, f: impl Fn(&str) -> String, drop: Option<&str>) -> PathBuf {
    let out = work().join(name);
    let mut z = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    let mut w = zip::ZipWriter::new(std::fs::File::create(&out).unwrap());
    for i in 0..z.len() {
        let mut e = z.by_index(i).unwrap();
        let n = e.name().to_string();
        if Some(n.as_str()) == drop {
            continue;
        }
        let mut b = Vec::new();
        std::io::Read::read_to_end(&mut e, &mut b).unwrap();
        if n == "SystemStructure.ssd" {
            b = f(&String::from_utf8(b).unwrap()).into_bytes();
        }
        w.start_file(n.as_str(), zip::write::SimpleFileOptions::default()).unwrap();
        w.write_all(&b).unwrap();
    }
    w.finish().unwrap();
    out
}

fn import_err(p: &Path) -> String {
    let e = import(p).expect_err("import must fail").to_string();
    assert!(e.contains(&p.display().to_string()), "names the file: {e}");
    e
}

#[test]
fn bad_ssp_files_are_one_clear_error_naming_file_and_element() {
    let (_, p, _) = exported("bad_base.ssp");
    // not a zip
    let nz = work().join("not_a_zip.ssp");
    std::fs::write(&nz, "hello").unwrap();
    let e = import_err(&nz);
    assert!(e.contains("not a zip"), "{e}");
    // no SSD
    let no = with_ssd(&p, "no_ssd.ssp", |s| s.to_string(), Some("SystemStructure.ssd"));
    let e = import_err(&no);
    assert!(e.contains("SystemStructure.ssd") && e.contains("no SystemStructure.ssd"), "{e}");
    // schema failure: a component without its required source
    let bad = with_ssd(&p, "schema.ssp", |s| s.replacen(" source=\"resources/Step.fmu\"", "", 1), None);
    let e = import_err(&bad);
    assert!(
        e.contains("<ssd:Component name=\"ref\">") && e.contains("'source' is missing") && e.contains("line"),
        "{e}"
    );
    // missing FMU
    let mf = with_ssd(&p, "missing_fmu.ssp", |s| s.to_string(), Some("resources/Encoder.fmu"));
    let e = import_err(&mf);
    assert!(
        e.contains("<ssd:Component name=\"enc\">")
            && e.contains("resources/Encoder.fmu")
            && e.contains("not in the archive"),
        "{e}"
    );
    // connection to an unknown connector
    let uc =
        with_ssd(&p, "unknown_connector.ssp", |s| s.replacen("endConnector=\"r\"", "endConnector=\"rr\"", 1), None);
    let e = import_err(&uc);
    assert!(e.contains("<ssd:Connection>") && e.contains("ctrl.rr") && e.contains("unknown connector"), "{e}");
    // binding for an unknown parameter
    let ub = with_ssd(&p, "unknown_param.ssp", |s| s.replacen("name=\"Kp\"", "name=\"Kq\"", 1), None);
    let e = import_err(&ub);
    assert!(
        e.contains("<ssv:Parameter name=\"Kq\">")
            && e.contains("<ssd:Component name=\"ctrl\">")
            && e.contains("unknown parameter"),
        "{e}"
    );
    // a Boolean bound to a Real parameter, and the same parameter bound twice
    let kp = |s: &str| {
        let a = s.find("<ssv:Parameter name=\"Kp\">").unwrap();
        let b = a + s[a..].find("</ssv:Parameter>").unwrap() + "</ssv:Parameter>".len();
        (a, b)
    };
    let tb = with_ssd(
        &p,
        "bool_to_real.ssp",
        |s| {
            let (a, b) = kp(s);
            format!("{}<ssv:Parameter name=\"Kp\"><ssv:Boolean value=\"true\"/></ssv:Parameter>{}", &s[..a], &s[b..])
        },
        None,
    );
    let e = import_err(&tb);
    assert!(e.contains("binding type mismatch") && e.contains("'Kp'") && e.contains("Real"), "{e}");
    let dup = with_ssd(
        &p,
        "duplicate_binding.ssp",
        |s| {
            let (a, b) = kp(s);
            format!("{}{}{}", &s[..b], &s[a..b], &s[b..])
        },
        None,
    );
    let e = import_err(&dup);
    assert!(e.contains("duplicate binding: 'Kp' is already bound"), "{e}");
    // the binding unit rule: a unit other than the FMU's is refused (no conversion), the FMU's own is read
    let in_unit = |unit: &'static str| {
        move |s: &str| {
            let (a, b) = kp(s);
            let value = &s[a..b];
            let v = value.find("value=\"").unwrap() + "value=\"".len();
            let end = v + value[v..].find('"').unwrap();
            format!(
                "{}<ssv:Parameter name=\"Kp\"><ssv:Real value=\"{}\" unit=\"{unit}\"/></ssv:Parameter>{}",
                &s[..a],
                &value[v..end],
                &s[b..]
            )
        }
    };
    let other = with_ssd(&p, "binding_unit.ssp", in_unit("N.m/rad"), None);
    let e = import_err(&other);
    assert!(
        e.contains("<ssv:Parameter name=\"Kp\">")
            && e.contains("binding unit mismatch: 'Kp' is given in 'N.m/rad'")
            && e.contains("declares it in 'N.m.s/rad'"),
        "{e}"
    );
    let same = with_ssd(&p, "binding_same_unit.ssp", in_unit("N.m.s/rad"), None);
    let d = import(&same).unwrap();
    let ctrl = d.instances.iter().find(|i| i.name == "ctrl").unwrap();
    assert_eq!(
        ctrl.params.get("Kp"),
        import(&p).unwrap().instances.iter().find(|i| i.name == "ctrl").unwrap().params.get("Kp")
    );
    // unsupported features: nested system, linear transformation with a factor, parameter mapping, signal dictionary
    let nest = with_ssd(
        &p,
        "nested.ssp",
        |s| s.replacen("<ssd:Elements>", "<ssd:Elements><ssd:System name=\"sub\"/>", 1),
        None,
    );
    let e = import_err(&nest);
    assert!(e.contains("<ssd:System name=\"sub\">") && e.contains("nested systems"), "{e}");
    let lt = with_ssd(
        &p,
        "factor.ssp",
        |s| {
            s.replacen(
                "endConnector=\"r\"/>",
                "endConnector=\"r\"><ssc:LinearTransformation factor=\"2\"/></ssd:Connection>",
                1,
            )
        },
        None,
    );
    let e = import_err(&lt);
    assert!(e.contains("<ssc:LinearTransformation>") && e.contains("factor 2"), "{e}");
    let pm = with_ssd(
        &p,
        "mapping.ssp",
        |s| s.replacen("<ssd:ParameterBinding>", "<ssd:ParameterBinding><ssd:ParameterMapping/>", 1),
        None,
    );
    let e = import_err(&pm);
    assert!(e.contains("<ssd:ParameterMapping>") && e.contains("parameter mappings"), "{e}");
    let sd = with_ssd(
        &p,
        "dict.ssp",
        |s| s.replacen("</ssd:Elements>", "</ssd:Elements><ssd:SignalDictionaries/>", 1),
        None,
    );
    let e = import_err(&sd);
    assert!(e.contains("<ssd:SignalDictionaries>") && e.contains("signal dictionaries"), "{e}");
}

/// `System::warnings`: under Jacobi coupling the sampled controller (feedthrough from r, y)
/// sees stale inputs and is named; the Encoder tolerates them and is not; Gauss–Seidel: none.
#[test]
fn jacobi_warns_about_the_sampled_controller_not_the_encoder() {
    let mut d = bench();
    assert!(d.build().unwrap().warnings().is_empty(), "Gauss–Seidel: no warnings");
    d.coupling = torsion_master::Coupling::Jacobi;
    let w = d.build().unwrap().warnings();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("instance 'ctrl' (IP)") && w[0].contains("enc.w -> ctrl.y") && w[0].contains("Jacobi"),
        "{}",
        w[0]
    );
    let sim = d.simulate(0.01, |_| {}).unwrap();
    assert_eq!(sim.warnings, w, "the simulation carries them");
}
