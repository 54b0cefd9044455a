//! Fuzzing of the SSP reader (issue 14): arbitrary text and byte-level mutations of a valid
//! SSD exported by torsion (the IP bench of 000 Sec. IV) through `import_ssd`, and random
//! corruptions of the `.ssp` archive (truncation, flipped bytes, a removed entry, a mutated
//! SSD inside) through `import`. Each is `Ok` or one error whose text names the file, never
//! a panic; a description imported from a corrupted archive checks or gives an error.
//!
//! `cargo test -p torsion-ssp --test ssp_fuzz` runs 64 cases per text target and 16 archives (seconds); more with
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
        std::fs::create_dir_all(&d).unwrap();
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
    let mut z = zip::ZipArchive::new(std::io::Cursor::new(valid().0.clone())).unwrap();
    (0..z.len())
        .map(|i| {
            let mut e = z.by_index(i).unwrap();
            let mut b = Vec::new();
            e.read_to_end(&mut b).unwrap();
            (e.name().to_string(), b)
        })
        .collect()
}

fn rezip(entries: &[(String, Vec<u8>)]) -> Vec<u8> {
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (n, b) in entries {
        w.start_file(n.as_str(), zip::write::SimpleFileOptions::default()).unwrap();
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
