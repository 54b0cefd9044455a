//! Fuzzing of the SSP reader (issues 14, 25): arbitrary text and byte-level mutations of a valid
//! SSD exported by torsion (the IP bench of 000 Sec. IV) through `import_ssd`; random
//! corruptions of the `.ssp` archive (truncation, flipped bytes, a removed entry, a mutated
//! SSD inside); SSPs with random parameter bindings (inline `ssd:ParameterValues` and `source`
//! references to `.ssv` files in, outside of and missing from the archive; values NaN, INF,
//! 1e400, of the wrong type or unit); and SSPs whose controller FMU is made foreign (its
//! `resources/torsion.json` removed) with a hostile `modelDescription.xml` (mutated text,
//! non-finite or overflowing start values, duplicate value references, deep nesting), all
//! through `import`. Each is `Ok` or one error whose text names the file, never a panic; a
//! description imported from a corrupted archive checks or gives an error.
//!
//! `cargo test -p torsion-ssp --test ssp_fuzz` runs 64 cases per text target, 16 corrupted archives
//! and 8 archives per binding and FMU target (seconds to a minute in a debug build); more with
//! `TORSION_FUZZ_CASES=N cargo test -p torsion-ssp --test ssp_fuzz`.

use proptest::prelude::*;
use std::io::{Read, Write};
use std::path::PathBuf;
use std::sync::OnceLock;
use torsion_blocks::plant::BenchParams;
use torsion_design::Controller;
use torsion_experiments::Experiment;
use torsion_ssp::{export, import, import_ssd, ExportOptions};

fn cases() -> u32 {
    std::env::var("TORSION_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(64)
}

/// This test binary's own work folder next to it, emptied once per process: files a previous
/// run left there (written by an older torsion, or by a failed run) are not taken for a user's.
fn work() -> PathBuf {
    static W: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    W.get_or_init(|| {
        let d = std::env::current_exe().unwrap().parent().unwrap().join("ssp_fuzz_work");
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("tmp")).unwrap();
        // the import cache of foreign FMUs ($TMPDIR/torsion-ssp-fmus) and unpacked FMUs stay in here
        std::env::set_var("TMPDIR", d.join("tmp"));
        d
    })
    .clone()
}

/// The exported archive (bytes) and its SSD text.
fn valid() -> &'static (Vec<u8>, String) {
    static V: OnceLock<(Vec<u8>, String)> = OnceLock::new();
    V.get_or_init(|| {
        let b = BenchParams::new(0, 5, 4).unwrap();
        let g = torsion_experiments::design::cra(&b, Controller::Ip).unwrap().gains;
        let d = Experiment::new(b, Controller::Ip, g).desc().unwrap();
        let p = work().join("valid.ssp");
        let e = export(&d, &p, &ExportOptions { stop_time: Some(1.0), ..Default::default() }).unwrap();
        (std::fs::read(&p).unwrap(), e.ssd)
    })
}

/// The entries of the valid archive: (name, bytes).
fn entries() -> Vec<(String, Vec<u8>)> {
    static E: OnceLock<Vec<(String, Vec<u8>)>> = OnceLock::new();
    E.get_or_init(|| {
        let mut z = zip::ZipArchive::new(std::io::Cursor::new(valid().0.clone())).unwrap();
        (0..z.len())
            .map(|i| {
                let mut e = z.by_index(i).unwrap();
                let mut b = Vec::new();
                e.read_to_end(&mut b).unwrap();
                (e.name().to_string(), b)
            })
            .collect()
    })
    .clone()
}

fn rezip(entries: &[(String, Vec<u8>)]) -> Vec<u8> {
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (n, b) in entries {
        // stored: deflating the FMUs' binaries in every case would be most of the time
        let stored = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
        w.start_file(n.as_str(), stored).unwrap();
        w.write_all(b).unwrap();
    }
    w.finish().unwrap().into_inner()
}

fn splice(mut s: Vec<u8>, edits: &[(prop::sample::Index, usize, String)]) -> Vec<u8> {
    for (at, len, with) in edits {
        let i = at.index(s.len().max(1)).min(s.len());
        let j = (i + len).min(s.len());
        s.splice(i..j, with.bytes());
    }
    s
}

fn read_ssd(text: &str) -> Result<(), TestCaseError> {
    if let Err(e) = import_ssd(text, "fuzz.ssd") {
        prop_assert!(e.to_string().contains("fuzz.ssd"), "the error names the file: {}", e);
    }
    Ok(())
}

/// Import the archive `bytes` (written to a file of its own); an `Ok` description is checked.
fn read_ssp(bytes: &[u8], tag: &str) -> Result<(), TestCaseError> {
    let p = work().join(format!("{tag}.ssp"));
    std::fs::write(&p, bytes).unwrap();
    match import(&p) {
        Ok(d) => {
            let _ = d.check();
        }
        Err(e) => prop_assert!(e.to_string().contains(&p.display().to_string()), "names the file: {}", e),
    }
    Ok(())
}

fn edits() -> impl Strategy<Value = Vec<(prop::sample::Index, usize, String)>> {
    proptest::collection::vec((any::<prop::sample::Index>(), 0usize..12, "[-0-9a-zA-Z.\"<>/=: e]{0,6}"), 1..5)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_is_refused_or_read(s in "\\PC{0,300}") {
        read_ssd(&s)?;
        read_ssd(&format!("<?xml version=\"1.0\"?>{s}"))?;
    }

    #[test]
    fn mutated_ssd_texts_are_refused_or_read(e in edits()) {
        if let Ok(text) = String::from_utf8(splice(valid().1.clone().into_bytes(), &e)) {
            read_ssd(&text)?;
        }
    }

}

proptest! {
    // An archive that still imports unpacks and checks its FMUs: about 1 s a case.
    #![proptest_config(ProptestConfig { cases: cases() / 4, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn corrupted_archives_are_refused_or_read(
        cut in any::<prop::sample::Index>(),
        flips in proptest::collection::vec((any::<prop::sample::Index>(), 1u8..=255), 0..4),
        how in 0u8..4,
        e in edits(),
        drop in any::<prop::sample::Index>(),
    ) {
        let (bytes, _) = valid();
        let b = match how {
            0 => bytes[..cut.index(bytes.len())].to_vec(),
            1 => {
                let mut b = bytes.clone();
                for (at, x) in &flips {
                    let i = at.index(b.len());
                    b[i] ^= x;
                }
                b
            }
            2 => {
                let mut es = entries();
                es.remove(drop.index(es.len()));
                rezip(&es)
            }
            _ => {
                let es: Vec<_> = entries()
                    .into_iter()
                    .map(|(n, b)| if n == "SystemStructure.ssd" { (n, splice(b, &e)) } else { (n, b) })
                    .collect();
                rezip(&es)
            }
        };
        read_ssp(&b, &format!("case{how}"))?;
    }
}

/// The SSD with `bindings` (inside `<ssd:ParameterBindings>`) added to its first component.
fn with_bindings(ssd: &str, bindings: &str) -> String {
    let at = ssd.find("</ssd:Component>").expect("a component");
    format!("{}<ssd:ParameterBindings>{bindings}</ssd:ParameterBindings>{}", &ssd[..at], &ssd[at..])
}

/// The name of the first component's FMU entry (its `source`).
fn first_source(ssd: &str) -> String {
    let c = ssd.find("<ssd:Component").unwrap();
    let s = c + ssd[c..].find("source=\"").unwrap() + "source=\"".len();
    ssd[s..s + ssd[s..].find('"').unwrap()].to_string()
}

const NAMES: &[&str] = &["Kp", "Ki", "Kd", "limit", "u", "y", "r", "nope", "", "Kp\u{0}", "a.b"];
const VALUES: &[&str] =
    &["1", "-0", "0.5", "NaN", "INF", "-inf", "1e400", "1e-400", "true", "0x10", "", " 3 ", "1e308"];
const TYPES: &[&str] = &["Real", "Integer", "Boolean", "String", "Enumeration"];
const UNITS: &[&str] = &["", " unit=\"N.m.s/rad\"", " unit=\"N.m/rad\"", " unit=\"\"", " unit=\"kg\""];
const SOURCES: &[&str] =
    &["params.ssv", "missing.ssv", "../params.ssv", "/etc/hostname", "resources/../params.ssv", ""];

fn parameters(ps: &[(usize, usize, usize, usize)]) -> String {
    ps.iter()
        .map(|&(n, t, v, u)| {
            let (n, t, v, u) =
                (NAMES[n % NAMES.len()], TYPES[t % TYPES.len()], VALUES[v % VALUES.len()], UNITS[u % UNITS.len()]);
            format!("<ssv:Parameter name=\"{n}\"><ssv:{t} value=\"{v}\"{u}/></ssv:Parameter>")
        })
        .collect()
}

fn parameter_set(ps: &[(usize, usize, usize, usize)]) -> String {
    format!(
        "<ssv:ParameterSet version=\"1.0\" name=\"p\"><ssv:Parameters>{}</ssv:Parameters></ssv:ParameterSet>",
        parameters(ps)
    )
}

/// Hostile edits of a model description: a start value made non-finite or overflowing, a value
/// reference repeated, deep nesting, an attribute of a megabyte.
fn hostile(md: &str, how: u8) -> String {
    let first = |s: &str, key: &str, with: &str| -> String {
        match s.find(key) {
            Some(i) => {
                let j = i + key.len() + s[i + key.len()..].find('"').unwrap_or(0);
                format!("{}{key}{with}{}", &s[..i], &s[j..])
            }
            None => s.to_string(),
        }
    };
    match how % 6 {
        0 => first(md, "start=\"", "NaN"),
        1 => first(md, "start=\"", "1e400"),
        2 => first(md, "start=\"", "-INF"),
        3 => {
            // the second variable takes the first's value reference
            const KEY: &str = "valueReference=\"";
            let value = |i: usize| (i, i + md[i..].find('"').unwrap_or(0));
            let Some(i) = md.find(KEY).map(|i| i + KEY.len()) else { return md.to_string() };
            let Some(j) = md[i..].find(KEY).map(|j| i + j + KEY.len()) else { return md.to_string() };
            let ((a, b), (c, d)) = (value(i), value(j));
            format!("{}{}{}", &md[..c], &md[a..b], &md[d..])
        }
        4 => md.replacen(
            "<ModelVariables>",
            &format!("<ModelVariables>{}{}", "<a>".repeat(2000), "</a>".repeat(2000)),
            1,
        ),
        _ => first(md, "description=\"", &"x".repeat(1 << 20)),
    }
}

/// The FMU `fmu` without `resources/torsion.json` (so a foreign FMU) and with its model
/// description changed by `f`.
fn foreign(fmu: &[u8], f: impl Fn(&str) -> Vec<u8>) -> Vec<u8> {
    let mut z = zip::ZipArchive::new(std::io::Cursor::new(fmu)).unwrap();
    let mut out = Vec::new();
    for i in 0..z.len() {
        let mut e = z.by_index(i).unwrap();
        let n = e.name().to_string();
        let mut b = Vec::new();
        e.read_to_end(&mut b).unwrap();
        if n == "resources/torsion.json" {
            continue;
        }
        if n == "modelDescription.xml" {
            b = f(&String::from_utf8_lossy(&b));
        }
        out.push((n, b));
    }
    rezip(&out)
}

proptest! {
    // Each case imports an archive (and, when it imports, checks it): about 1 s a case.
    #![proptest_config(ProptestConfig { cases: (cases() / 8).max(1), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn ssps_with_random_bindings_are_refused_or_read(
        inline in proptest::collection::vec((0usize..64, 0usize..8, 0usize..64, 0usize..8), 0..5),
        file in proptest::collection::vec((0usize..64, 0usize..8, 0usize..64, 0usize..8), 0..5),
        src in 0usize..16,
        e in edits(),
        mutate in any::<bool>(),
    ) {
        let ssd = &valid().1;
        let mut b = format!("<ssd:ParameterBinding><ssd:ParameterValues>{}</ssd:ParameterValues></ssd:ParameterBinding>", parameter_set(&inline));
        if let Some(source) = SOURCES.get(src) {
            b += &format!("<ssd:ParameterBinding source=\"{source}\"/>");
        }
        let mut text = with_bindings(ssd, &b).into_bytes();
        let mut ssv = format!("<?xml version=\"1.0\"?><ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"f\"><ssv:Parameters>{}</ssv:Parameters></ssv:ParameterSet>", parameters(&file)).into_bytes();
        if mutate {
            ssv = splice(ssv, &e);
            text = splice(text, &e[..1]);
        }
        let es: Vec<_> = entries()
            .into_iter()
            .map(|(n, b)| if n == "SystemStructure.ssd" { (n, text.clone()) } else { (n, b) })
            .chain(std::iter::once(("params.ssv".to_string(), ssv)))
            .collect();
        read_ssp(&rezip(&es), "bindings")?;
    }

    #[test]
    fn ssps_with_a_hostile_foreign_fmu_are_refused_or_read(
        how in 0u8..8,
        e in edits(),
    ) {
        let ssd = &valid().1;
        let source = first_source(ssd);
        let es: Vec<_> = entries()
            .into_iter()
            .map(|(n, b)| {
                if n != source {
                    return (n, b);
                }
                let f = foreign(&b, |md| match how {
                    0 | 1 => splice(md.as_bytes().to_vec(), &e),
                    2 => Vec::new(),
                    h => hostile(md, h - 3).into_bytes(),
                });
                (n, f)
            })
            .collect();
        read_ssp(&rezip(&es), &format!("foreign{how}"))?;
    }
}
